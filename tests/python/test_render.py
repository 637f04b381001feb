"""relief.render, relief.load_texture, relief.read_image, Render.save and
Render.stored against `relief render`."""

import threading

import numpy as np
import pytest

import relief


def test_builtin_equals_cli(cli, tmp_path):
    out = tmp_path / "cli.png"
    cli.ok("render", "--texture", "builtin:plaster", "--mode", "2.5d", "--s",
           "0.2", "--theta", "55", "--phi", "30", "--size", "40x24", "--out", out)
    r = relief.render("builtin:plaster", mode="2.5d", s=0.2, theta=55, phi=30,
                      size=(40, 24))
    assert r.image.shape == (24, 40) and r.image.dtype == np.float32
    assert r.format == "uint8"
    stored = r.stored()
    assert stored.dtype == np.uint8
    np.testing.assert_array_equal(stored, relief.read_image(out))
    r.save(tmp_path / "py.png")
    np.testing.assert_array_equal(relief.read_image(tmp_path / "py.png"),
                                  relief.read_image(out))


def test_photograph_file_equals_cli_and_array(cli, tmp_path):
    # A 16-bit RGB "photograph" made by relief itself (a sphere render of a
    # colour array), then rendered from the file and from its array.
    rng = np.random.default_rng(3)
    rgb = rng.integers(0, 65536, size=(30, 20, 3), dtype=np.uint16)
    src = relief.render(rgb, mode="warp")
    assert src.format == "uint16" and src.image.shape == (30, 20, 3)
    photo = tmp_path / "photo.png"
    src.save(photo)
    stored = relief.read_image(photo)
    assert stored.dtype == np.uint16
    np.testing.assert_array_equal(stored, rgb)

    out = tmp_path / "cli.png"
    cli.ok("render", "--texture", photo, "--object", "cylinder", "--size",
           "32x32", "--theta", "60", "--out", out)
    from_file = relief.render(photo, object="cylinder", size="32x32", theta=60)
    from_array = relief.render(stored, object="cylinder", size=(32, 32), theta=60)
    np.testing.assert_array_equal(from_file.stored(), relief.read_image(out))
    np.testing.assert_array_equal(from_file.image, from_array.image)
    np.testing.assert_array_equal(from_file.mask, from_array.mask)


def test_array_dtypes_and_layouts():
    rng = np.random.default_rng(1)
    gray8 = rng.integers(0, 256, size=(16, 12), dtype=np.uint8)
    as_float = gray8 / 255.0
    a = relief.render(gray8, mode="diffuse", theta=30)
    b = relief.render(as_float, mode="diffuse", theta=30)
    assert a.format == "uint8" and b.format == "float"
    np.testing.assert_array_equal(a.image, b.image)
    # Plane contract: pixel (x, y) is texel (x, y) times cos(theta).
    np.testing.assert_allclose(a.image, as_float * np.cos(np.radians(30)),
                               atol=1e-6)
    # Strided views (no copy of them is needed) equal contiguous arrays.
    big = rng.random((40, 30))
    view = big[::2, 1::3]
    assert not view.flags.c_contiguous
    np.testing.assert_array_equal(relief.render(view).image,
                                  relief.render(np.ascontiguousarray(view)).image)
    transposed = big.T
    np.testing.assert_array_equal(
        relief.render(transposed).image,
        relief.render(np.ascontiguousarray(transposed)).image)
    # (h, w, 1) is gray; gray + alpha ignores alpha.
    np.testing.assert_array_equal(relief.render(big[:, :, None]).image,
                                  relief.render(big).image)
    ga = np.stack([big, np.zeros_like(big)], axis=-1)
    np.testing.assert_array_equal(relief.render(ga).image,
                                  relief.render(big).image)
    # float32 RGB gives a colour render.
    rgb = rng.random((8, 8, 3)).astype(np.float32)
    r = relief.render(rgb, mode="2.5d")
    assert r.image.shape == (8, 8, 3) and r.format == "float"


def test_output_is_not_copied_and_views_are_read_only():
    r = relief.render("builtin:plaster", size=(64, 64))
    # The image owns no data of its own: a capsule holds the render's buffer.
    assert not r.image.flags.owndata and r.image.base is not None
    assert r.image.flags.writeable and r.image.flags.c_contiguous
    r.image[0, 0] = 0.25  # writable, and the caller's own
    assert r.mask.dtype == np.bool_ and not r.mask.flags.writeable
    assert not r.coverage.flags.writeable
    image, mask = r
    assert image is r.image and mask is r.mask
    with pytest.raises(ValueError):
        r.mask[0, 0] = False


def test_texture_object():
    t = relief.load_texture("builtin:plaster")
    assert (t.width, t.height, t.format, t.is_color) == (512, 512, "uint8", False)
    gray = t.gray
    assert gray.shape == (512, 512) and not gray.flags.writeable
    assert t.median() == pytest.approx(float(np.median(gray)), abs=0)
    assert t.mean() == pytest.approx(float(gray.mean()), rel=1e-12)
    assert t.quantile(0.05) == pytest.approx(float(np.quantile(gray, 0.05)), abs=1e-15)
    assert relief.load_texture(t) is t
    assert "plaster" in relief.builtin_textures()
    a = relief.render(t, theta=70, size=(32, 32), object="sphere")
    b = relief.render("builtin:plaster", theta=70, size=(32, 32), object="sphere")
    np.testing.assert_array_equal(a.image, b.image)


def test_a_changed_file_is_read_again(tmp_path):
    path = tmp_path / "t.png"
    first = relief.render(np.full((4, 4), 0.2), mode="warp")
    first.save(path)
    t1 = relief.load_texture(path)
    assert relief.load_texture(path) is t1  # unchanged: kept
    relief.render(np.full((4, 6), 0.6), mode="warp").save(path)
    t2 = relief.load_texture(path)
    assert t2 is not t1 and (t2.width, t2.median()) == (6, pytest.approx(0.6, abs=1 / 255))


def test_clear_caches_forgets_kept_textures(tmp_path):
    path = tmp_path / "t.png"
    relief.render(np.full((4, 4), 0.3), mode="warp").save(path)
    t1 = relief.load_texture(path)
    assert relief.load_texture(path) is t1
    relief.clear_caches()
    t2 = relief.load_texture(path)
    assert t2 is not t1 and t2.median() == pytest.approx(t1.median(), abs=0)
    assert relief.load_texture("builtin:plaster").median() == pytest.approx(0.55, abs=0.01)


def test_linear_equals_cli(cli, tmp_path):
    out = tmp_path / "lin.png"
    cli.ok("render", "--texture", "builtin:plaster", "--size", "16x16",
           "--linear", "--out", out)
    r = relief.render("builtin:plaster", size=(16, 16), linear=True)
    np.testing.assert_array_equal(r.stored(), relief.read_image(out))
    plain = relief.render("builtin:plaster", size=(16, 16))
    assert not np.array_equal(r.image, plain.image)


def test_supersampled_mask_and_coverage():
    r = relief.render("builtin:plaster", object="sphere", size=(48, 48),
                      supersample=2)
    assert 0 < r.mask.sum() < 48 * 48
    assert np.all(r.coverage[r.mask] == 1.0)
    edge = (r.coverage > 0) & (r.coverage < 1)
    assert edge.any() and not r.mask[edge].any()
    assert np.all(r.image[~(r.coverage > 0)] == np.float32(0.5))


@pytest.mark.parametrize("kwargs, flags", [
    (dict(mode="glossy"), ["--mode", "glossy"]),
    (dict(s=1.5), ["--s", "1.5"]),
    (dict(object="cube"), ["--object", "cube"]),
    (dict(size="0x4"), ["--size", "0x4"]),
    (dict(offset="1,x"), ["--offset", "1,x"]),
    (dict(theta=200), ["--theta", "200"]),
    (dict(fiducial="middle"), ["--fiducial", "middle"]),
    (dict(supersample=40), ["--supersample", "40"]),
])
def test_bad_values_raise_the_cli_message(cli, tmp_path, kwargs, flags):
    expected = cli.error("render", *flags, "--out", tmp_path / "x.png")
    with pytest.raises(relief.InputError) as e:
        relief.render("builtin:plaster", **kwargs)
    assert isinstance(e.value, ValueError)
    assert [str(e.value)] == expected


def test_bad_textures(cli, tmp_path):
    missing = tmp_path / "missing.png"
    expected = cli.error("render", "--texture", missing, "--out", tmp_path / "x.png")
    with pytest.raises(relief.InputError) as e:
        relief.render(missing)
    assert [str(e.value)] == expected
    with pytest.raises(relief.InputError, match="texel \\(1, 0\\) has value 1.5"):
        relief.render(np.array([[0.5, 1.5]]))
    with pytest.raises(relief.InputError, match="has value nan"):
        relief.render(np.array([[0.5, np.nan]]))
    with pytest.raises(relief.InputError, match="dtype int64 is not uint8"):
        relief.render(np.zeros((4, 4), dtype=np.int64))
    with pytest.raises(relief.InputError, match="5 channels"):
        relief.render(np.zeros((4, 4, 5)))
    with pytest.raises(relief.InputError, match="1 dimensions"):
        relief.render(np.zeros(4))
    with pytest.raises(relief.InputError, match="empty array"):
        relief.render(np.zeros((0, 4)))
    with pytest.raises(relief.InputError, match=str(missing)):
        relief.read_image(missing)


def test_threads_render_concurrently():
    # One renderer per thread: concurrent renders (the GIL is released)
    # give each thread its own, correct image.
    expected = {t: relief.render("builtin:plaster", theta=t, size=(64, 64)).image
                for t in (10, 50, 80)}
    results = {}

    def work(theta):
        for _ in range(3):
            results[theta] = relief.render("builtin:plaster", theta=theta,
                                           size=(64, 64)).image

    threads = [threading.Thread(target=work, args=(t,)) for t in expected]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for theta, image in expected.items():
        np.testing.assert_array_equal(results[theta], image)


@pytest.mark.parametrize("texture", [
    None, "builtin:nope", "", np.array([["a"]]), np.zeros((2, 2), dtype=object),
    np.zeros((2, 2, 2, 2)), np.zeros((2, 2), dtype=np.complex64),
    np.zeros((70000, 2)), np.full((2, 2), np.inf), -np.ones((2, 2)),
    np.zeros((2, 2), dtype=">f8"),
])
def test_nonsense_raises_never_crashes(texture):
    with pytest.raises(relief.InputError):
        relief.render(texture)


@pytest.mark.parametrize("image", [
    None, np.zeros((2, 2), dtype=object), np.zeros((2, 2, 2, 2)),
    np.zeros((2, 2), dtype=np.int32), np.zeros((0, 3)),
])
def test_statistics_nonsense_raises(image):
    with pytest.raises(relief.InputError):
        relief.statistics(image)
