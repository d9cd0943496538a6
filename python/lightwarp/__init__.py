"""lightwarp: light warping for enhanced surface depiction (Vergne et al. 2009), in numpy.

    import lightwarp
    r = lightwarp.Renderer()                      # one device, reused by every call
    rgba = r.render("bunny.obj", style="cartoon", size=(320, 240))   # (240, 320, 4) uint8
    curv = r.curvature(lightwarp.Mesh(vertices, faces))               # dict: "picture", "ku", ...
    lines = r.lines("part.glb", settings={"lines": {"width": 2}})     # list of lightwarp.Line

Settings are the command line's presets and keys (``lightwarp styles show KEY``), checked
with the same messages; bad input raises :class:`lightwarp.Error` (a ``ValueError``).
"""

from ._lightwarp import Error, Frame, Line, Mesh, NormalImage, Renderer, __version__

__all__ = ["Error", "Frame", "Line", "Mesh", "NormalImage", "Renderer", "__version__"]
