"""Type stub of the Rust extension (lightwarp._lightwarp); lightwarp re-exports all of it."""

from os import PathLike
from typing import Literal, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

Path = Union[str, PathLike]
Input = Union[None, Path, "Mesh", "NormalImage"]
Settings = dict  # {"section": {"key": value}} or {"section.key": value}, as presets hold them
Size = Tuple[int, int]

class Error(ValueError):
    """Bad input, settings or device; the message is the one the command line prints."""

class Mesh:
    """A triangle mesh from arrays, checked and welded as a mesh file is."""

    def __init__(
        self,
        vertices: npt.ArrayLike,
        faces: npt.ArrayLike,
        normals: Optional[npt.ArrayLike] = None,
        colors: Optional[npt.ArrayLike] = None,
    ) -> None:
        """vertices (N, 3) floats; faces (M, 3) integers indexing them; normals (N, 3);
        colors (N, 3) linear RGB floats in [0, 1], or uint8 sRGB."""
    @property
    def vertex_count(self) -> int:
        """Vertices after welding."""
    @property
    def face_count(self) -> int:
        """Triangles after dropping degenerate ones."""

class NormalImage:
    """A picture of view-space normals (x right, y up, z towards the viewer), decoded as
    the command line decodes a normal image file."""

    def __init__(
        self,
        array: npt.ArrayLike,
        mask: Optional[npt.ArrayLike] = None,
        albedo: Optional[npt.ArrayLike] = None,
        depth: Optional[npt.ArrayLike] = None,
        encoding: Literal["auto", "linear", "srgb", "signed"] = "auto",
        green: Literal["auto", "up", "down"] = "auto",
    ) -> None:
        """array (H, W, 3 or 4): uint8 or uint16 encode n*0.5+0.5, floats as `encoding`
        says; mask (H, W): surface where >= half the dtype's range (or True); albedo
        (H, W, 3 or 4): uint8/uint16 sRGB or float linear; depth (H, W) in image heights,
        <= 0 is background."""
    @staticmethod
    def open(
        normals: Path,
        mask: Optional[Path] = None,
        albedo: Optional[Path] = None,
        depth: Optional[Path] = None,
        encoding: Literal["auto", "linear", "srgb", "signed"] = "auto",
        green: Literal["auto", "up", "down"] = "auto",
    ) -> "NormalImage":
        """Reads a normal image file (PNG, WebP or EXR) and its companion files."""
    @property
    def size(self) -> Size:
        """(width, height) in pixels."""
    @property
    def encoding(self) -> Literal["linear", "srgb", "signed"]:
        """The encoding used (the guess, when given "auto")."""
    @property
    def green(self) -> Literal["up", "down"]:
        """The green convention used (the guess, when given "auto")."""

class Line:
    """A polyline in output pixels (x right, y down)."""

    points: npt.NDArray[np.float32]
    """(K, 2) points; a closed line does not repeat its first point."""
    kind: Literal["silhouettes", "creases", "ridges", "valleys", "suggestive"]
    """The kind, named as --lines=KINDS names it."""
    closed: bool
    """Whether the last point joins the first."""
    def __len__(self) -> int: ...

class Frame:
    """Everything one call makes."""

    verb: Literal["render", "curvature", "lines"]
    """The verb that ran (a style for another verb runs that verb)."""
    picture: npt.NDArray[np.uint8]
    """(H, W, 4) sRGB8 RGBA, equal to the PNG the command line writes."""
    radiance: Optional[npt.NDArray[np.float32]]
    """(H, W, 4) linear radiance of a render (None for other verbs)."""
    occlusion: Optional[npt.NDArray[np.float32]]
    """(H, W) ambient occlusion of a render with occlusion on, premultiplied by coverage
    like the radiance (None otherwise)."""
    channels: dict
    """The descriptor's (H, W) float32 channels by raw EXR name (curvature views)."""
    lines: list
    """The polylines found, as Line."""
    svg: str
    """The SVG document the command line writes for -o x.svg."""
    warnings: list
    """Warnings for the user (also issued through Python's warnings)."""

class Renderer:
    """One device and its compiled pipelines, reused by every call; safe to share between
    threads (the GIL is released while rendering)."""

    def __init__(self, backend: Literal["auto", "vulkan", "gl", "metal", "dx12"] = "auto") -> None: ...
    @property
    def adapter(self) -> str:
        """The adapter, backend and driver."""
    def render(
        self,
        input: Input = None,
        style: Optional[Path] = None,
        size: Optional[Size] = None,
        settings: Optional[Settings] = None,
    ) -> npt.NDArray[np.uint8]:
        """Warped lighting: (H, W, 4) uint8, equal to `lightwarp render ... -o x.png`."""
    def curvature(
        self,
        input: Input = None,
        style: Optional[Path] = None,
        size: Optional[Size] = None,
        settings: Optional[Settings] = None,
    ) -> dict:
        """A curvature view: "picture" (H, W, 4) uint8 and the descriptor's channels
        ("depth", "nx", "ny", "nz", "coverage", "ws", "wc", "ku", "kv", "ux", "uy", "H"),
        (H, W) float32 each."""
    def lines(
        self,
        input: Input = None,
        style: Optional[Path] = None,
        size: Optional[Size] = None,
        settings: Optional[Settings] = None,
    ) -> list:
        """Line drawing: the polylines, as a list of Line."""
    def frame(
        self,
        input: Input = None,
        verb: Literal["render", "curvature", "lines"] = "render",
        style: Optional[Path] = None,
        size: Optional[Size] = None,
        settings: Optional[Settings] = None,
    ) -> Frame:
        """Everything the verb makes: picture, radiance, channels, lines and SVG."""
