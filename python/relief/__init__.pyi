# Type stubs of the relief module (python/relief/__init__.py; docs/PYTHON.md).
import os
from typing import Any, Iterator, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

PathLike = Union[str, os.PathLike[str]]
TextureLike = Union[PathLike, npt.ArrayLike, "Texture"]
Pair = Union[str, Tuple[float, float], Sequence[float]]
Columns = Mapping[str, Sequence[Any]]

class InputError(ValueError): ...

class ProtocolError(InputError):
    diagnostics: list[str]

class ReliefError(RuntimeError): ...
class ReliefWarning(UserWarning): ...

class Record(dict[str, Any]):
    def __getattr__(self, name: str) -> Any: ...

class Texture:
    @property
    def name(self) -> str: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def format(self) -> str: ...
    @property
    def is_color(self) -> bool: ...
    @property
    def gray(self) -> npt.NDArray[np.float64]: ...
    def median(self) -> float: ...
    def mean(self) -> float: ...
    def quantile(self, p: float) -> float: ...

class Render:
    image: npt.NDArray[np.float32]
    mask: npt.NDArray[np.bool_]
    coverage: npt.NDArray[np.float32]
    format: str
    warnings: list[str]
    def __iter__(self) -> Iterator[npt.NDArray[Any]]: ...
    def stored(self) -> npt.NDArray[Any]: ...
    def save(self, path: PathLike) -> None: ...
    def statistics(self, *, black_level: float = ...) -> Record: ...

class Protocol:
    @property
    def file(self) -> str: ...
    @property
    def directory(self) -> str: ...
    @property
    def text(self) -> str: ...
    @property
    def sha256(self) -> str: ...
    @property
    def task(self) -> str: ...
    @property
    def design(self) -> str: ...
    @property
    def settings(self) -> dict[str, Any]: ...
    @property
    def conditions(self) -> list[dict[str, Any]]: ...
    @property
    def staircases(self) -> list[dict[str, Any]]: ...
    def trial_list(self, observer: str, session: int = 1) -> list[dict[str, Any]]: ...
    def trial_list_tsv(self, observer: str, session: int = 1) -> str: ...

class Analysis:
    tables: dict[str, dict[str, list[Any]]]
    out: Optional[str]
    fits: list[Record]
    group: list[Record]
    scaling: list[Record]
    warnings: list[str]
    report: str
    input_kind: str
    files: list[Tuple[str, str]]
    observers: list[str]
    condition_columns: list[str]
    family: str
    files_written: list[str]
    def table(self, name: str = "fits") -> Any: ...

def builtin_textures() -> list[str]: ...
def clear_caches() -> None: ...
def load_texture(texture: TextureLike, *, linear: bool = False) -> Texture: ...
def render(
    texture: TextureLike = "builtin:plaster",
    *,
    object: PathLike = "plane",
    mode: str = "2.5d",
    s: float = 0.09,
    theta: float = 40.0,
    phi: float = 0.0,
    size: Optional[Pair] = None,
    fiducial: Union[str, float] = "median",
    profile: str = "paper",
    roughness: float = 0.3,
    camera: str = "orthographic",
    fov: float = 30.0,
    mapping: str = "orthographic",
    texture_scale: float = 1.0,
    offset: Optional[Pair] = None,
    rotate: Optional[Pair] = None,
    background: float = 0.5,
    supersample: int = 1,
    threads: int = 0,
    linear: bool = False,
) -> Render: ...
def statistics(
    image: Union[npt.ArrayLike, Render],
    mask: Optional[npt.ArrayLike] = None,
    *,
    black_level: float = ...,
) -> Record: ...
def read_image(path: PathLike) -> npt.NDArray[Any]: ...
def load_protocol(path: PathLike) -> Protocol: ...
def simulate(
    protocol: Union[PathLike, Protocol],
    model: str,
    *,
    observers: int = 1,
    data: PathLike = "data",
    session: Optional[int] = None,
    resume: bool = False,
) -> list[Record]: ...
def generate_stimuli(
    out: PathLike,
    *,
    stimuli: Optional[Sequence[Mapping[str, Any]]] = None,
    grid: Optional[Mapping[str, Any]] = None,
    protocol: Union[PathLike, Protocol, None] = None,
    observer: Optional[str] = None,
    session: int = 1,
    levels: Optional[Sequence[float]] = None,
    format: str = "png",
    force: bool = False,
    jobs: int = 0,
    **base: Any,
) -> Record: ...
def analyse(
    data: Union[PathLike, Columns, Any, Sequence[Union[PathLike, Columns, Any]]],
    out: Optional[PathLike] = None,
    *,
    input_kind: str = "auto",
    x: str = "s",
    by: Union[str, Sequence[str]] = (),
    family: str = "normal",
    guess: Union[str, float, None] = None,
    lapse: Union[str, float, None] = None,
    guess_bounds: Sequence[float] = (0.0, 0.5),
    lapse_bounds: Sequence[float] = (0.0, 0.06),
    models: Union[str, Sequence[str]] = ("independent", "shared", "tanpower"),
    overdispersion: str = "none",
    bootstrap: int = 0,
    seed: int = 1,
    threads: int = 0,
    ci: float = 0.95,
    criteria: Union[float, Sequence[float]] = (),
    scaling: Union[str, Sequence[str]] = ("bradley-terry", "thurstone"),
    plots: Optional[bool] = None,
) -> Analysis: ...
