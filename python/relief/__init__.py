"""Relief from Python: stimuli, experiments and analysis for perceived
surface roughness and 2.5D texture mapping (Pont, Sen & Hanrahan 2007).

The functions here do what the ``relief`` commands do, through the same
libraries, and take and return NumPy arrays and plain Python data:

* :func:`render` -- one stimulus (``relief render``), from a texture file, a
  built-in texture or an array; :func:`load_texture` keeps a texture for
  many renders.
* :func:`statistics` -- the image statistics of ``relief stats``.
* :func:`read_image` -- an image file's stored values.
* :func:`load_protocol` -- a validated protocol, its conditions and trial
  lists (``relief protocol check``).
* :func:`generate_stimuli` -- a stimulus set in a folder (``relief stimuli``).
* :func:`simulate` -- simulated observers (``relief simulate``).
* :func:`analyse` -- psychometric fits (``relief analyse``), from files or a
  pandas DataFrame / dict of columns.

Bad input raises :class:`InputError` (a ``ValueError``) with the command's
one-line message (without the ``relief <command>:`` prefix); a protocol with
problems raises :class:`ProtocolError`, whose ``diagnostics`` lists each;
internal failures (a write error) raise :class:`ReliefError` (a
``RuntimeError``). The GIL is released while the libraries render, fit and
bootstrap, so Python threads can work in parallel. docs/PYTHON.md has the
whole guide.
"""

import csv as _csv
import itertools as _itertools
import math as _math
import numbers as _numbers
import os as _os
import tempfile as _tempfile
import warnings as _warnings

import numpy as _np

from . import _relief
from ._relief import InputError, Protocol, ProtocolError, ReliefError, Texture

__version__ = _relief.__version__

__all__ = [
    "Analysis",
    "InputError",
    "Protocol",
    "ProtocolError",
    "Record",
    "ReliefError",
    "ReliefWarning",
    "Render",
    "Texture",
    "analyse",
    "builtin_textures",
    "clear_caches",
    "generate_stimuli",
    "load_protocol",
    "load_texture",
    "read_image",
    "render",
    "simulate",
    "statistics",
]


class ReliefWarning(UserWarning):
    """A warning of the libraries (e.g. a texture without a usable fiducial);
    the commands print the same text as ``relief: warning: ...``."""


class Record(dict):
    """A dict whose keys are also attributes: ``fit.models["tanpower"].k.value``
    is ``fit["models"]["tanpower"]["k"]["value"]``."""

    def __getattr__(self, name):
        try:
            return self[name]
        except KeyError:
            raise AttributeError(name) from None

    def __dir__(self):
        return list(self.keys()) + list(super().__dir__())


def _records(value):
    if isinstance(value, dict):
        return Record((k, _records(v)) for k, v in value.items())
    if isinstance(value, list):
        return [_records(v) for v in value]
    return value


def _warn(messages):
    for message in messages:
        _warnings.warn(message, ReliefWarning, stacklevel=3)


def _number_text(value, what):
    """The shortest text that reads back as `value` (as the CLI takes it)."""
    if isinstance(value, bool) or not isinstance(value, _numbers.Real):
        raise InputError(f"{what}: {value!r} is not a number")
    return repr(float(value)) if not isinstance(value, _numbers.Integral) else str(int(value))


def _pair_text(value, what, sep):
    """(a, b) as "a<sep>b"; a string is passed on as it is."""
    if value is None:
        return ""
    if isinstance(value, str):
        return value
    try:
        a, b = value
    except (TypeError, ValueError):
        raise InputError(f"{what}: {value!r} is not a pair") from None
    return _number_text(a, what) + sep + _number_text(b, what)


# --- textures and renders


def builtin_textures():
    """Names accepted as ``builtin:NAME`` (e.g. ``"plaster"``)."""
    return list(_relief._builtin_textures())


def load_texture(texture, *, linear=False):
    """A :class:`Texture` for many renders (its median, quantiles and tables
    are computed once).

    ``texture`` is an image file name (8/16-bit or float, gray or RGB, alpha
    ignored), ``"builtin:NAME"``, or a NumPy array of shape (height, width)
    or (height, width, channels) with 1 (gray), 2 (gray + alpha), 3 (RGB) or
    4 (RGBA) channels, dtype uint8 (v/255), uint16 (v/65535), float32 or
    float64 (values as stored, in [0, 1]). Row 0 is the image's top row, as
    in a file. An array is read in place through its strides (any layout; no
    copy of it is made) into the texture's double-precision gray values.
    ``linear=True`` decodes 8/16-bit sRGB values to linear (``--linear``).
    Built-ins are made once per process; a file is read again when it
    changed on disk (its size, modification time or inode), the last 16
    files being kept (:func:`clear_caches` forgets them). Raises InputError for a missing or invalid file, a bad dtype or
    shape, or values outside [0, 1] (naming the texel).
    """
    if isinstance(texture, Texture):
        return texture
    if isinstance(texture, (str, _os.PathLike)):
        return _load_texture_source(_os.fspath(texture), bool(linear))
    array = _np.asarray(texture)
    return _relief._texture_from_array(array, bool(linear), "array")


def clear_caches():
    """Forgets every kept texture, mesh, shading table and physical reference
    (they are made again when next needed), freeing their memory."""
    _relief._clear_caches()


def _load_texture_source(source, linear):
    # The module's texture cache keys a file by its absolute path, size,
    # modification time and inode: a notebook that rewrites a file gets the
    # new texture.
    if not source.startswith("builtin:"):
        source = _os.path.abspath(source)
    return _relief._load_texture(source, linear, True)


class Render:
    """One rendered stimulus.

    Attributes:
      image: float32 array (height, width) for gray textures, (height, width,
        3) for colour, unquantised values in [0, 1] (the render's own buffer;
        no copy was made). Pixels outside the object hold the background.
      mask: bool array (height, width), read-only: pixels whose every sample
        sees the object (the mask of the statistics).
      coverage: float32 array (height, width), read-only: the fraction of
        each pixel's samples that see the object.
      format: "uint8", "uint16" or "float": the texture's sample format, which
        :meth:`save` keeps where the file format allows.
      warnings: the renderer's one-line warnings (also issued as
        :class:`ReliefWarning`).

    ``image, mask = relief.render(...)`` unpacks the two arrays.
    """

    __slots__ = ("image", "mask", "coverage", "format", "warnings")

    def __init__(self, image, mask, coverage, format, warnings):
        self.image = image
        self.mask = mask
        self.coverage = coverage
        self.format = format
        self.warnings = list(warnings)

    def __iter__(self):
        return iter((self.image, self.mask))

    def __repr__(self):
        shape = "x".join(str(n) for n in self.image.shape)
        return f"<relief.Render {shape} {self.format}, {int(self.mask.sum())} object pixels>"

    def stored(self):
        """The image as ``relief render --out`` stores it in the texture's
        format: uint8 round(255 v), uint16 round(65535 v), or float32 (values
        clamped to [0, 1])."""
        return _relief._quantize(self.image, self.format)

    def save(self, path):
        """Writes the image as ``relief render --out PATH`` does (the format
        from the extension, the texture's bit depth kept where it allows;
        written to a temporary file and renamed)."""
        _relief._write_image(_os.fspath(path), self.image, self.format)

    def statistics(self, *, black_level=2.0 / 255.0):
        """The statistics of the object's pixels from the unquantised values,
        as ``relief render --stats`` computes them (see :func:`statistics`)."""
        return statistics(self.image, self.mask, black_level=black_level)


def render(texture="builtin:plaster", *, object="plane", mode="2.5d", s=0.09,
           theta=40.0, phi=0.0, size=None, fiducial="median", profile="paper",
           roughness=0.3, camera="orthographic", fov=30.0,
           mapping="orthographic", texture_scale=1.0, offset=None, rotate=None,
           background=0.5, supersample=1, threads=0, linear=False):
    """Renders one stimulus, as ``relief render`` does (on the CPU).

    ``texture``: a file name, ``"builtin:NAME"``, a NumPy array or a
    :class:`Texture` (see :func:`load_texture`). The keywords are the
    command's flags: ``object`` plane, cylinder, sphere, torus or an OBJ
    file; ``mode`` warp, diffuse, blackshot or 2.5d; ``s`` in [0, 1];
    ``theta`` (degrees from the view axis, [0, 180]) and ``phi`` (azimuth,
    degrees, 0 = light from +x); ``size`` (width, height) or "WxH" (default:
    the texture's size for the plane -- pixel (x, y) takes texel (x, y) --
    512 x 512 otherwise); ``fiducial`` "median", "mean" or a value;
    ``profile`` "paper" or "smooth"; ``roughness`` (blackshot's alpha);
    ``camera`` orthographic or perspective with ``fov`` degrees; ``mapping``
    orthographic or uv; ``texture_scale``; ``offset`` (x, y) texels;
    ``rotate`` (x, y) degrees; ``background`` gray level; ``supersample``
    N x N samples per pixel; ``threads`` (0: all cores); ``linear`` decodes
    sRGB textures and encodes the image back (``--linear``).

    Returns a :class:`Render` (``image, mask = relief.render(...)``). Raises
    InputError with the command's message for any invalid value (e.g.
    ``--mode 'x' is not warp, diffuse, blackshot or 2.5d``). The GIL is
    released while rendering.
    """
    tex = load_texture(texture, linear=linear)
    options = {
        "object": _os.fspath(object), "mode": str(mode), "s": float(s),
        "theta": float(theta), "phi": float(phi),
        "size": _pair_text(size, "size", "x"),
        "fiducial": fiducial if isinstance(fiducial, str) else _number_text(fiducial, "fiducial"),
        "profile": str(profile), "roughness": float(roughness),
        "camera": str(camera), "fov": float(fov), "mapping": str(mapping),
        "texture_scale": float(texture_scale),
        "offset": _pair_text(offset, "offset", ","),
        "rotate": _pair_text(rotate, "rotate", ","),
        "background": float(background), "supersample": int(supersample),
        "threads": int(threads), "linear": bool(linear),
    }
    result = Render(*_relief._render(tex, options))
    _warn(result.warnings)
    return result


def statistics(image, mask=None, *, black_level=2.0 / 255.0):
    """The image statistics of ``relief stats`` over the object's pixels.

    ``image``: an array (height, width) or (height, width, channels), uint8
    (v/255), uint16 (v/65535) or float (as stored), read in place; colour is
    reduced to gray by the Rec. 709 weights; a :class:`Render` gives its
    unquantised image and mask. ``mask``: an array (height, width), non-zero
    for object pixels; without one, an alpha channel (>= 0.5) is the mask
    (as ``relief stats`` uses a file's), else every pixel counts.

    Returns a :class:`Record` with ``pixels``, ``mean``, ``sd`` (population),
    ``p5``, ``p50``, ``p95`` (numpy's default percentiles), ``contrast`` =
    (p95 - p5) / (2 p50), ``blackshot`` (fraction <= ``black_level``),
    ``skewness``, ``kurtosis``, ``bimodality``, ``histogram`` (256 bins, bin k
    counts round(255 v) = k) and ``notes``. Undefined values (e.g. contrast
    when p50 = 0, anything of an empty mask) are None with a note, never NaN.
    """
    if isinstance(image, Render):
        if mask is None:
            mask = image.mask
        image = image.image
    return Record(_relief._statistics(_np.asarray(image), mask, float(black_level)))


def read_image(path):
    """An image file's stored values as an array in its own sample type
    (uint8, uint16 or float32), shape (height, width) or (height, width,
    channels), row 0 the file's first row. ``relief.render(read_image(p))``
    equals ``relief.render(p)``. Raises InputError with the command's message
    for a missing or unreadable file."""
    return _relief._read_image(_os.fspath(path))


# --- protocols, simulated observers, stimulus sets


def load_protocol(path):
    """Reads and validates a protocol (``relief protocol check``).

    Returns a :class:`Protocol` with ``file``, ``directory``, ``text``,
    ``sha256``, ``task``, ``design``, ``settings`` (every section as nested
    dicts, defaults resolved), ``conditions`` (a list of dicts: condition,
    object, texture, theta_deg, phi_deg, s, test_mode, reference_mode),
    ``staircases``, and ``trial_list(observer, session=1)`` (the session's
    trial list as a list of dicts, exactly as ``relief run`` and ``relief
    simulate`` generate it; ``trial_list_tsv`` gives the saved table).
    Raises ProtocolError listing every problem as "FILE:LINE: key: message".
    """
    return _relief._load_protocol(_os.fspath(path))


def _protocol(protocol):
    if isinstance(protocol, Protocol):
        return protocol
    return load_protocol(protocol)


def simulate(protocol, model, *, observers=1, data="data", session=None,
             resume=False):
    """Runs simulated observers sim01..simN through a protocol, headless, as
    ``relief simulate PROTOCOL --model MODEL --observers N --data DIR``
    does, writing the same files.

    ``protocol``: a path or a :class:`Protocol`. ``model``:
    ``"psychometric:family=weibull,kappa=0.05,k=1,beta=3,lapse=0.02,seed=7"``
    or ``"contrast:noise=0.1,seed=7"`` (protocols/README.md). ``session``:
    the session number (default: the next free one; with ``resume``, the
    latest). ``resume`` continues unfinished sessions and skips finished
    ones. Returns one :class:`Record` per observer: observer, session, run,
    trials, trials_this_run, completed, skipped, and the paths of log,
    sidecar, session_json and trial_list.
    """
    p = _protocol(protocol)
    rows = _relief._simulate(p, str(model), int(observers), _os.fspath(data),
                             None if session is None else int(session), bool(resume))
    return [Record(r) for r in rows]


def _cell_values(values):
    """The keyword values of one stimulus, in the CLI's text forms."""
    out = {}
    for key, value in values.items():
        if key == "size":
            out[key] = _pair_text(value, "size", "x")
        elif key == "fiducial" and not isinstance(value, str):
            out[key] = _number_text(value, "fiducial")
        elif key in ("texture", "object"):
            out[key] = _os.fspath(value)
        elif isinstance(value, _np.generic):
            out[key] = value.item()
        else:
            out[key] = value
    return out


def generate_stimuli(out, *, stimuli=None, grid=None, protocol=None,
                     observer=None, session=1, levels=None, format="png",
                     force=False, jobs=0, **base):
    """Renders a stimulus set into the folder ``out``, as ``relief stimuli``
    does: each distinct stimulus once, only what changed on a rerun, with
    manifest.tsv and its sidecar.

    Give exactly one of:

    * ``grid``: a dict of arrays or lists, e.g. ``{"mode": ["diffuse",
      "2.5d"], "theta": np.arange(10, 81, 10)}``: every combination (the
      first key outermost, as ``--grid``), the other keys from ``base``;
    * ``stimuli``: a list of dicts, one per stimulus (keys as ``base``);
    * ``protocol``: a path or :class:`Protocol`: every condition's stimuli,
      or with ``observer`` (and ``session``) that session's exact ones;
      ``levels`` adds staircase levels.

    ``base`` keys (the ``--grid`` keys): mode, s, theta, phi, texture
    (a file or "builtin:NAME"), object, size ((w, h) or "WxH"), fiducial,
    profile, roughness, texture_scale, offset_x, offset_y, background.
    ``format``: png, tif, exr, ...; ``force`` renders everything again;
    ``jobs``: concurrent renders (0: all cores). Ctrl-C stops cleanly
    (KeyboardInterrupt after the manifest is written).

    Returns a :class:`Record`: out, total, rendered, up_to_date,
    manifest_path, fingerprint, warnings, seconds, and ``manifest``: the
    table as a dict of columns (``pandas.DataFrame(result.manifest)``), with
    ``path``, each image's path.
    """
    given = sum(x is not None for x in (stimuli, grid, protocol))
    if given != 1:
        raise InputError("give stimuli, grid or protocol (exactly one)")
    if protocol is None and (observer is not None or levels is not None):
        raise InputError("observer, session and levels are only used with a protocol")
    if protocol is not None and base:
        raise InputError(f"{sorted(base)[0]} is only used with stimuli or grid")
    specs = None
    if grid is not None:
        if not isinstance(grid, dict) or not grid:
            raise InputError("grid: expected a dict of KEY: values")
        keys = list(grid)
        axes = []
        for key in keys:
            values = grid[key]
            if isinstance(values, (str, bytes)) or _np.ndim(values) == 0:
                values = [values]
            values = list(_np.asarray(values).tolist()) if not isinstance(values, list) else values
            if not values:
                raise InputError(f"grid '{key}': no values")
            axes.append(values)
        specs = []
        for combination in _itertools.product(*axes):
            cell = dict(base)
            cell.update(zip(keys, combination))
            specs.append(_cell_values(cell))
    elif stimuli is not None:
        specs = []
        for entry in stimuli:
            cell = dict(base)
            cell.update(entry)
            specs.append(_cell_values(cell))
    p = _protocol(protocol) if protocol is not None else None
    summary = Record(_relief._generate_stimuli(
        specs, p, _os.fspath(out), str(format), bool(force), int(jobs),
        "" if observer is None else str(observer), int(session),
        [float(v) for v in (levels if levels is not None else [])]))
    _warn(summary.warnings)
    manifest = _read_table(summary.manifest_path)
    folder = _os.path.dirname(summary.manifest_path)
    manifest["path"] = [_os.path.join(folder, f) for f in manifest.get("file", [])]
    summary["manifest"] = manifest
    return summary


# --- analysis


def _column_value(value, where):
    if value is None:
        return "n/a"
    if isinstance(value, (bool, _np.bool_)):
        return "1" if value else "0"
    if isinstance(value, _numbers.Integral):
        return str(int(value))
    if isinstance(value, _numbers.Real):
        value = float(value)
        return "n/a" if _math.isnan(value) else repr(value)
    text = str(value)
    if any(c in text for c in "\t\n\r"):
        raise InputError(f"{where}: a tab or line break in {text!r}")
    return text


def _write_frame(frame, path):
    """A DataFrame or dict of columns as the tab-separated table `relief
    analyse` reads (numbers that read back exactly, n/a for missing)."""
    if hasattr(frame, "to_dict") and hasattr(frame, "columns"):
        columns = {str(c): list(frame[c]) for c in frame.columns}
    elif isinstance(frame, dict):
        columns = {str(k): list(_np.asarray(v).tolist()) if not isinstance(v, list) else v
                   for k, v in frame.items()}
    else:
        raise InputError(f"{type(frame).__name__} is neither a file name, a DataFrame nor a dict of columns")
    if not columns:
        raise InputError("a table without columns")
    lengths = {len(v) for v in columns.values()}
    if len(lengths) != 1:
        raise InputError("the columns have different lengths: " +
                         ", ".join(f"{k} {len(v)}" for k, v in columns.items()))
    for name in columns:
        if any(c in name for c in "\t\n\r") or name == "":
            raise InputError(f"column name {name!r} is empty or has a tab or line break")
    with open(path, "w", encoding="utf-8", newline="") as f:
        f.write("\t".join(columns) + "\n")
        for row in zip(*columns.values()):
            f.write("\t".join(_column_value(v, f"column value") for v in row) + "\n")


def _read_table(path):
    """A TSV table written by relief (header row, n/a for missing) as a dict
    of columns: numbers as int or float, n/a as None."""
    with open(path, encoding="utf-8", newline="") as f:
        rows = list(_csv.reader(f, delimiter="\t", quoting=_csv.QUOTE_NONE))
    if not rows:
        return {}
    header, body = rows[0], rows[1:]
    columns = {}
    for i, name in enumerate(header):
        raw = [r[i] if i < len(r) else "n/a" for r in body]
        columns[name] = _convert_column(raw)
    return columns


def _convert_column(raw):
    present = [v for v in raw if v not in ("n/a", "")]
    for kind in (int, float):
        try:
            values = [kind(v) for v in present]
        except ValueError:
            continue
        it = iter(values)
        return [None if v in ("n/a", "") else next(it) for v in raw]
    return [None if v in ("n/a", "") else v for v in raw]


class Analysis:
    """The result of :func:`analyse`.

    Attributes:
      fits: one :class:`Record` per observer and condition: observer,
        condition (column -> value), data (the counts per angle: theta_deg,
        x, n, k), models (name -> fit: curves with threshold, slope, alpha,
        beta, guess, lapse, rho as {value, se, lo, hi, free}, loglik,
        deviance, aic, kappa and k of tanpower, warnings, ...), comparisons
        (likelihood-ratio tests) and warnings.
      group: across observers (when more than one): model, condition,
        theta_deg, quantity, n_observers, mean, sd, sem.
      scaling: paired-comparison scale values per method.
      tables: each table ``relief analyse`` writes (fits, models, tests,
        group, scaling; those that apply) as a dict of columns, ready for
        ``pandas.DataFrame`` (:meth:`table` makes one).
      warnings, report (the command's terminal summary), input_kind, files,
        observers, family, out (the folder, or None when it was temporary),
        files_written.
    """

    def __init__(self, summary, tables, out):
        self._summary = _records(summary)
        self.tables = tables
        self.out = out

    def __getattr__(self, name):
        if name.startswith("_"):
            raise AttributeError(name)
        try:
            return self._summary[name]
        except KeyError:
            raise AttributeError(name) from None

    def __repr__(self):
        return (f"<relief.Analysis {self._summary['input_kind']}: "
                f"{len(self._summary['fits'])} fit(s), "
                f"{len(self._summary['scaling'])} scaling(s)>")

    def table(self, name="fits"):
        """Table ``name`` (fits, models, tests, group, scaling) as a pandas
        DataFrame (pandas must be installed)."""
        import pandas
        if name not in self.tables:
            raise KeyError(f"no table '{name}' (tables: {', '.join(self.tables)})")
        return pandas.DataFrame(self.tables[name])


_TABLES = ("fits", "models", "tests", "group", "scaling")


def analyse(data, out=None, *, input_kind=None, x=None, by=None,
            family=None, guess=None, lapse=None, guess_bounds=None,
            lapse_bounds=None, models=None, overdispersion=None, prior=None,
            intervals=None, bootstrap=None, bootstrap_kind=None, seed=None,
            threads=None, ci=None, criteria=None, scaling=None, response=None,
            correct=None, observer=None, theta=None, max_input_mib=None,
            random_effects=None, population_spread=None,
            quadrature_points=None, plots=None):
    """Psychometric fits, as ``relief analyse INPUT... --out OUT`` does
    (docs/ANALYSIS.md), returning the fits as Python objects.

    ``data``: a file or folder name (trial logs, aggregated x/n/k tables,
    paired tables, PsychoPy or jsPsych files), a pandas DataFrame or a dict
    of columns with the same columns as such a file, or a list of these. A
    DataFrame is handed over as the table ``dataframe.tsv``
    (``dataframeN.tsv`` for the N-th of several), so its observers are named
    as a file's (an ``observer`` or ``participant_id`` column; else "all"
    for an aggregated table, the file name "dataframe" for trial logs), and a
    message about line L means row L - 2.
    ``out``: the folder for fits.tsv, fits.json, the plots and report.html;
    None writes them to a temporary folder that is removed (and makes no
    plots unless ``plots=True``).

    Every other keyword is the command's flag of that name (``models`` is
    ``--model``, ``criteria`` ``--criterion``), checked by the same library
    function as the command line, so the same values are accepted, refused
    and defaulted; a keyword left at None is a flag not given. ``guess`` and
    ``lapse`` are a number or "free"; ``models`` any of independent, shared,
    tanpower, all, hierarchical; ``prior`` none, default or a TOML file;
    ``intervals`` profile or wald; ``bootstrap`` replicates with ``seed`` and
    ``bootstrap_kind``; ``scaling`` thurstone, bradley-terry.

    Returns an :class:`Analysis`. The estimates equal those of ``relief
    analyse`` on the same table. Raises InputError with the command's
    message for bad input. The GIL is released during fits and bootstraps.
    """
    items = data if isinstance(data, (list, tuple)) else [data]
    if not items:
        raise InputError("no input files")
    frames = [d for d in items if not isinstance(d, (str, _os.PathLike))]

    def as_list(value):
        return [value] if isinstance(value, (str, _numbers.Real)) else list(value)

    def rate(value, what):
        return value if isinstance(value, str) else _number_text(value, what)

    given = {
        "input_kind": input_kind, "x": x, "by": by, "family": family,
        "guess": guess, "lapse": lapse, "guess_bounds": guess_bounds,
        "lapse_bounds": lapse_bounds, "models": models,
        "overdispersion": overdispersion, "prior": prior,
        "intervals": intervals, "bootstrap": bootstrap,
        "bootstrap_kind": bootstrap_kind, "seed": seed, "threads": threads,
        "ci": ci, "criteria": criteria, "scaling": scaling,
        "response": response, "correct": correct, "observer": observer,
        "theta": theta, "max_input_mib": max_input_mib,
        "random_effects": random_effects,
        "population_spread": population_spread,
        "quadrature_points": quadrature_points,
    }
    convert = {
        "by": lambda v: [str(c) for c in as_list(v)],
        "models": lambda v: [str(m) for m in as_list(v)],
        "scaling": lambda v: [str(m) for m in as_list(v)],
        "criteria": lambda v: [float(c) for c in as_list(v)],
        "guess_bounds": lambda v: [float(b) for b in v],
        "lapse_bounds": lambda v: [float(b) for b in v],
        "guess": lambda v: rate(v, "--guess"),
        "lapse": lambda v: rate(v, "--lapse"),
        "bootstrap": int, "seed": int, "threads": int, "max_input_mib": int,
        "quadrature_points": int, "ci": float,
        "prior": _os.fspath,
    }
    options = {}
    for key, value in given.items():
        if value is None:
            continue
        options[key] = convert.get(key, str)(value)
    options["plots"] = bool(plots) if plots is not None else out is not None
    with _tempfile.TemporaryDirectory(prefix="relief-analyse-") as scratch:
        inputs = []
        names = {}
        for item in items:
            if isinstance(item, (str, _os.PathLike)):
                inputs.append(_os.fspath(item))
                continue
            name = "dataframe.tsv" if len(frames) == 1 else f"dataframe{len(names) + 1}.tsv"
            path = _os.path.join(scratch, "in", name)
            _os.makedirs(_os.path.dirname(path), exist_ok=True)
            _write_frame(item, path)
            names[path] = name
            inputs.append(path)
        folder = _os.fspath(out) if out is not None else _os.path.join(scratch, "out")
        try:
            summary = _relief._analyse(inputs, folder, options)
        except InputError as e:
            message = str(e)
            for path, name in names.items():
                message = message.replace(path, name)
            raise InputError(message) from None
        for path, name in names.items():
            summary["files"] = [(name if f == path else f, k) for f, k in summary["files"]]
        tables = {}
        for table in _TABLES:
            path = _os.path.join(folder, table + ".tsv")
            if _os.path.exists(path):
                tables[table] = _read_table(path)
    _warn(summary["warnings"])
    return Analysis(summary, tables, _os.fspath(out) if out is not None else None)
