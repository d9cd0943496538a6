"""The Python side of the package's speed figure: RUNS renders of one mesh through
lightwarp.Renderer.render (each call translates its settings, renders with the GIL released
and returns the picture as a numpy array), as examples/render_loop.rs does in Rust:
`python python/benchmarks/render_loop.py [MESH] [RUNS] [STYLE] [WxH]`
(defaults: tests/data/bunny.obj, 100, the default render, 320x240)."""

import sys
import time

import lightwarp


def main(mesh="tests/data/bunny.obj", runs="100", style="-", size="320x240"):
    runs, style = int(runs), None if style == "-" else style
    w, h = (int(v) for v in size.split("x"))
    r = lightwarp.Renderer()
    r.render(mesh, style=style, size=(w, h))  # warm-up: shaders compiled, mesh and environment prepared
    t = time.perf_counter()
    for _ in range(runs):
        r.render(mesh, style=style, size=(w, h))
    total = time.perf_counter() - t
    print(f"python: {runs} renders of {mesh} at {w}x{h} ({style or 'default'}): "
          f"{total:.2f} s, {total / runs * 1e3:.1f} ms each ({r.adapter})")


if __name__ == "__main__":
    main(*sys.argv[1:])
