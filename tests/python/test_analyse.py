"""relief.analyse from files, a pandas DataFrame and a dict of columns,
against `relief analyse` on the same tables."""

import os

import numpy as np
import pandas as pd
import pytest

import relief

MODEL = ("psychometric:family=weibull,kappa=0.05,k=1,beta=3,lapse=0.02,"
         "seed=7,realtime=false")


def aggregated():
    # Two angles, five levels each: counts of a normal psychometric function.
    rows = []
    for theta, mu in ((30, 0.06), (60, 0.03)):
        for x in (0.01, 0.03, 0.05, 0.07, 0.09):
            p = 0.5 * (1 + np.tanh((x - mu) / 0.02))
            rows.append({"theta_deg": theta, "x": x, "n": 40, "k": int(round(40 * p))})
    return pd.DataFrame(rows)


def fits_equal(cli_table, py_table):
    assert cli_table.keys() == py_table.keys()
    for key in cli_table:
        assert cli_table[key] == py_table[key], key


def test_dataframe_equals_cli(cli, tmp_path):
    frame = aggregated()
    table = tmp_path / "table.tsv"
    frame.to_csv(table, sep="\t", index=False)
    cli.ok("analyse", table, "--out", tmp_path / "cli", "--family", "logistic",
           "--no-plots")
    result = relief.analyse(frame, family="logistic")
    assert result.out is None and result.input_kind == "aggregated"
    expected = relief._read_table(tmp_path / "cli" / "fits.tsv")
    got = result.tables["fits"]
    # The same table, to the last digit (an aggregated table without an
    # observer column is observer "all", from a file or a frame).
    assert set(got["observer"]) == {"all"}
    fits_equal(expected, got)
    # Python objects: one fit (one observer), its three models.
    (fit,) = result.fits
    assert set(fit.models) == {"independent", "shared", "tanpower"}
    curves = fit.models["independent"].curves
    assert [c.theta_deg for c in curves] == [30, 60]
    thresholds = [c.threshold.value for c in curves]
    rows = [i for i, m in enumerate(got["model"]) if m == "independent"]
    assert thresholds == [got["threshold"][i] for i in rows]
    assert fit.models["tanpower"].k.value is not None
    assert fit.data[0].n == [40] * 5
    df = result.table("fits")
    assert isinstance(df, pd.DataFrame) and len(df) == len(got["model"])
    # A dict of columns is the same table.
    as_dict = relief.analyse({c: list(frame[c]) for c in frame.columns},
                             family="logistic")
    fits_equal(got, as_dict.tables["fits"])


def test_trial_logs_and_out_folder(cli, source_dir, tmp_path):
    protocol = os.path.join(source_dir, "protocols", "roughness-2afc.toml")
    relief.simulate(protocol, MODEL, observers=2, data=tmp_path / "data")
    cli.ok("analyse", tmp_path / "data", "--out", tmp_path / "cli", "--no-plots",
           "--family", "weibull", "--bootstrap", "20", "--seed", "3")
    result = relief.analyse(tmp_path / "data", tmp_path / "py", family="weibull",
                            bootstrap=20, seed=3, plots=False)
    assert result.out == str(tmp_path / "py")
    assert os.path.exists(tmp_path / "py" / "fits.json")
    assert result.input_kind == "trials" and result.observers == ["sim01", "sim02"]
    fits_equal(relief._read_table(tmp_path / "cli" / "fits.tsv"), result.tables["fits"])
    assert result.group and "group" in result.tables
    assert "observer sim01" in result.report
    lapse = result.fits[0].models["independent"].curves[0].lapse
    assert lapse.free in (True, False) and (lapse.lo is None) == (lapse.hi is None)


def test_paired_scaling(tmp_path):
    pairs = {"a": ["2.5d", "2.5d", "diffuse"], "b": ["diffuse", "warp", "warp"],
             "a_wins": [30, 35, 28], "b_wins": [10, 5, 12]}
    result = relief.analyse(pairs, scaling=["bradley-terry"])
    assert result.input_kind == "paired" and not result.fits
    (scale,) = result.scaling
    assert scale.method == "bradley-terry"
    assert [i.item for i in scale.scale] == ["2.5d", "diffuse", "warp"]
    assert scale.scale[0].value.value == 0
    assert result.tables["scaling"]["item"] == ["2.5d", "diffuse", "warp"]


def test_bad_input_raises_the_cli_message(cli, tmp_path):
    frame = aggregated()
    frame.loc[3, "k"] = 99  # more "yes" than trials
    table = tmp_path / "dataframe.tsv"
    frame.to_csv(table, sep="\t", index=False)
    (expected,) = cli.error("analyse", table, "--out", tmp_path / "o")
    with pytest.raises(relief.InputError) as e:
        relief.analyse(frame)
    assert str(e.value) == expected.replace(str(table), "dataframe.tsv")
    assert str(e.value).startswith("dataframe.tsv:5:")
    with pytest.raises(relief.InputError, match="--family: unknown family 'probit'"):
        relief.analyse(aggregated(), family="probit")
    with pytest.raises(relief.InputError, match="--guess: 'often'"):
        relief.analyse(aggregated(), guess="often")
    with pytest.raises(relief.InputError, match="different lengths"):
        relief.analyse({"x": [1, 2], "n": [3], "k": [1]})
    with pytest.raises(relief.InputError, match="missing.tsv"):
        relief.analyse(tmp_path / "missing.tsv")


def test_keywords_are_the_command_flags():
    # The same library function checks both: the command's refusals.
    with pytest.raises(relief.InputError,
                       match="--seed does nothing without --bootstrap N"):
        relief.analyse(aggregated(), seed=3)
    with pytest.raises(relief.InputError,
                       match="--lapse-bounds does nothing without --lapse free"):
        relief.analyse(aggregated(), lapse_bounds=(0, 0.1))
    with pytest.raises(relief.InputError, match="--intervals: expected profile or wald"):
        relief.analyse(aggregated(), intervals="exact")
    # Flags that only the command line had before: a prior, Wald intervals.
    result = relief.analyse(aggregated(), prior="default", intervals="wald",
                            models="independent")
    (fit,) = result.fits
    assert set(fit.models) == {"independent"}
    assert all(c.threshold.value is not None
               for c in fit.models["independent"].curves)
