"""``usdretime render``: the viewer's picture drawn offscreen through EGL, for scripts, docs and tests."""

from __future__ import annotations

import argparse
import sys
from typing import Any


from usdretime.errors import UsdRetimeError, WriteError
from usdretime.viewer.session_open import open_session


def egl_context() -> Any:
    """A standalone EGL OpenGL 3.3 context (no window, no display needed)."""
    import moderngl

    try:
        return moderngl.create_standalone_context(backend="egl")
    except Exception as e:  # every way EGL can be missing ends here: say it in one line
        raise UsdRetimeError(f"cannot create an offscreen OpenGL context through EGL ({str(e).splitlines()[0]})") from None


def camera_for(session: Any, spec: Any) -> Any:
    """The Camera showing the session's view: a named view or a camera prim (a matrix view is shown as front)."""
    from usdretime.viewer.camera import named_camera, prim_camera

    base = named_camera(spec if spec in ("front", "side", "top") else "front", session.shot.up_axis)
    if isinstance(spec, str) and spec.startswith("/"):
        return prim_camera(session.shot.stage, spec, base)
    return base


def render_command(args: argparse.Namespace) -> int:
    from usdretime.viewer.actions import room_above
    from usdretime.viewer.frame import Layout, framed_camera, project, render_offscreen, Picture
    from usdretime.viewer.picture import place_sketch
    from usdretime.viewer.png import write_png

    from pathlib import Path

    from usdretime.io.atomic import check_output

    check_output(Path(args.output), "image", force=args.force)  # before the work: refuse at once
    session, sketch = open_session(args)
    made_of = tuple(Path(layer.realPath) for layer in session.shot.stage.GetUsedLayers() if layer.realPath)
    ctx = egl_context()
    try:
        layout = Layout(args.size, chart=args.chart, timeline=args.timeline)
        camera = camera_for(session, session.view_spec)
        sketch_px = None
        if sketch is not None:
            report = session.take(sketch)
            if not report.result.ok:
                print(f"usdretime render: the sketch does not match: {report.result.error}", file=sys.stderr)
        if camera.prim_matrix is None:
            extra = None
            if sketch is not None:
                extra = room_above(session, camera)
            pic = Picture(ctx, session.shot.stage)
            camera = framed_camera(session, camera, layout, pic, session.shot.start, extra)
            pic.release()
            if extra is not None:
                box = project(camera, layout, extra)
                sketch_px = place_sketch(sketch.xy, box.min(axis=0), box.max(axis=0))
        elif sketch is not None:
            path_px = project(camera, layout, session.path.positions)
            sketch_px = place_sketch(sketch.xy, path_px.min(axis=0), path_px.max(axis=0))
        if args.time is not None:
            session.playback.playing = False
            session.playback.scrub(args.time)  # the timeline's playhead shows --time too, not the start
        img = render_offscreen(ctx, session, camera, args.size, time=args.time, chart=args.chart,
                               timeline=args.timeline, sketch_px=sketch_px)
        try:
            write_png(args.output, img, force=args.force, protected=made_of)
        except OSError as e:
            raise WriteError(f"{args.output}: cannot write the image ({e.strerror or e})") from None
        print(f"wrote {args.output} ({args.size[0]}x{args.size[1]}, {ctx.info['GL_RENDERER']})")
    finally:
        ctx.release()
    return 0
