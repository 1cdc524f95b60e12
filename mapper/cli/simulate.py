"""``floorplan simulate SPEC|synthetic:SEED --out DIR``."""

from __future__ import annotations

import dataclasses
import json

from mapper.cli.common import Progress, add_config_arguments, load, prepare_out_dir


def add_arguments(parser) -> None:
    parser.add_argument("building", metavar="SPEC|synthetic:SEED",
                        help="a building spec (datasets/synthetic/*.toml) or synthetic:SEED for a procedural one")
    parser.add_argument("--out", required=True, metavar="DIR", help="folder to write (TUM layout + camera.json + gt/)")
    parser.add_argument("--frames", type=int, metavar="N", help="number of frames (default: simulation.frames)")
    parser.add_argument("--views", choices=("tour", "random"), help="a walking tour or random single views")
    parser.add_argument("--no-noise", action="store_true", help="exact depth and colour, no sensor model")
    parser.add_argument("--workers", type=int, default=2, metavar="N", help="render in N processes (default 2)")
    add_config_arguments(parser)


def run(args) -> int:
    from mapper.sources.synthetic.source import SyntheticSource, parse_synthetic
    from mapper.sources.synthetic.writer import write_simulation

    config = load(args)
    changes = {}
    if args.frames is not None:
        changes["frames"] = args.frames
    if args.views is not None:
        changes["views"] = args.views
    if args.no_noise:
        changes["noise"] = False
    if changes:
        config = dataclasses.replace(config, simulation=dataclasses.replace(config.simulation, **changes))
    spec, seed = parse_synthetic(args.building)
    source = SyntheticSource(spec, config, seed, args.building)
    out = prepare_out_dir(args.out)
    summary = write_simulation(source, out, args.workers, Progress("simulate"))
    print(json.dumps(summary))
    return 0
