"""``floorplan export floorplan.json --svg FILE --dxf FILE [--png FILE]``: a plan for CAD, a browser, a picture."""

from __future__ import annotations

from pathlib import Path


def add_arguments(parser) -> None:
    parser.add_argument("plan", metavar="floorplan.json", help="a plan written by floorplan map (schema floorplan/1)")
    parser.add_argument("--svg", metavar="FILE", help="write an SVG drawing (viewBox in metres, layers, 1:50 sheet)")
    parser.add_argument("--dxf", metavar="FILE", help="write a DXF for CAD (layers WALLS, DOORS, ROOMS, TEXT; metres)")
    parser.add_argument("--png", metavar="FILE", help="write a PNG picture of the SVG drawing (cairosvg)")
    parser.add_argument("--png-width", type=int, default=1600, metavar="PX", help="PNG width in pixels (default 1600)")


def run(args) -> int:
    from frame_parser.errors import InputError
    from mapper.export.dxf import write_dxf
    from mapper.export.json import read_plan
    from mapper.export.svg import render_svg, svg_to_png

    if not (args.svg or args.dxf or args.png):
        raise InputError("nothing to write: give --svg FILE, --dxf FILE and/or --png FILE")
    if args.png_width < 16:
        raise InputError(f"--png-width must be >= 16, got {args.png_width}")
    plan = read_plan(args.plan)
    targets = [Path(p) for p in (args.svg, args.dxf, args.png) if p]
    for target in targets:
        if target.is_dir():
            raise InputError(f"{target}: is a folder; give a file name")
        if not target.parent.exists():
            raise InputError(f"{target.parent}: no such folder")
    title = f"floor plan: {args.plan}"
    svg = render_svg(plan, title=title)
    written = []
    writers = ((args.svg, lambda path: Path(path).write_text(svg, encoding="utf-8")),
               (args.dxf, lambda path: write_dxf(plan, path)),
               (args.png, lambda path: svg_to_png(svg, path, args.png_width)))
    for target, write in writers:
        if not target:
            continue
        try:
            write(target)
        except OSError as error:  # permission, a full disk, cairo's CAIRO_STATUS_WRITE_ERROR
            reason = "not writable" if isinstance(error, PermissionError) or "WRITE_ERROR" in str(error) else \
                f"cannot write ({error.strerror or error})"
            raise InputError(f"{target}: {reason}") from None
        written.append(target)
    print(f"export: {len(plan.walls)} walls, {len(plan.doors)} doors, {len(plan.rooms)} rooms -> {', '.join(written)}")
    return 0
