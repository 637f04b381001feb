"""relief.statistics and Render.statistics against numpy and `relief stats`
/ `relief render --stats`."""

import json

import numpy as np
import pytest

import relief


def test_against_numpy():
    rng = np.random.default_rng(5)
    image = rng.random((20, 30))
    st = relief.statistics(image)
    v = image.ravel()
    assert st.pixels == v.size
    assert st.mean == pytest.approx(v.mean(), rel=1e-12)
    assert st.sd == pytest.approx(v.std(), rel=1e-12)
    for key, q in (("p5", 5), ("p50", 50), ("p95", 95)):
        assert st[key] == pytest.approx(np.percentile(v, q), rel=1e-12)
    assert st.contrast == pytest.approx((st.p95 - st.p5) / (2 * st.p50), rel=1e-12)
    assert st.histogram.shape == (256,) and st.histogram.sum() == v.size
    np.testing.assert_array_equal(
        st.histogram, np.bincount(np.rint(v * 255).astype(int), minlength=256))


def test_mask_alpha_and_undefined():
    image = np.linspace(0, 1, 100).reshape(10, 10)
    mask = np.zeros((10, 10), dtype=bool)
    mask[:5] = True
    st = relief.statistics(image, mask)
    assert st.pixels == 50
    assert st.p50 == pytest.approx(np.median(image[:5]))
    # An alpha channel >= 0.5 is the mask without one.
    ga = np.stack([image, mask.astype(float)], axis=-1)
    assert relief.statistics(ga).pixels == 50
    # p50 = 0: contrast undefined, with a note, never NaN.
    st = relief.statistics(np.zeros((4, 4), dtype=np.uint8))
    assert st.contrast is None and st.notes
    assert st.blackshot == 1.0
    with pytest.raises(relief.InputError, match="mask"):
        relief.statistics(image, np.ones((3, 3)))
    with pytest.raises(relief.InputError, match="black_level"):
        relief.statistics(image, black_level=2)


def test_equals_relief_stats(cli, tmp_path):
    r = relief.render("builtin:plaster", object="sphere", size=(40, 40))
    path = tmp_path / "img.png"
    r.save(path)
    out = cli.ok("stats", path).splitlines()
    header, row = out[0].split("\t"), out[1].split("\t")
    cli_stats = dict(zip(header, row))
    st = relief.statistics(relief.read_image(path))
    for key in ("mean", "sd", "p5", "p50", "p95", "contrast", "blackshot"):
        assert float(cli_stats[key]) == st[key], key
    assert int(cli_stats["pixels"]) == st.pixels == 1600


def test_render_statistics_equal_render_stats(cli, tmp_path):
    stats = tmp_path / "s.json"
    cli.ok("render", "--texture", "builtin:plaster", "--object", "torus",
           "--size", "48x32", "--theta", "65", "--stats", stats, "--out",
           tmp_path / "t.png")
    expected = json.loads(stats.read_text())
    r = relief.render("builtin:plaster", object="torus", size=(48, 32), theta=65)
    st = r.statistics()
    assert st.pixels == expected["pixels"] == int(r.mask.sum())
    for key in ("mean", "sd", "p5", "p50", "p95", "contrast", "blackshot",
                "skewness", "kurtosis", "bimodality"):
        assert st[key] == expected[key], key
    assert list(st.histogram) == expected["histogram"]["counts"]
    assert relief.statistics(r).p95 == st.p95
