"""``floorplan batch SOURCE... --out DIR``: map many sequences in parallel on Dask, then a summary table.

A :class:`distributed.LocalCluster` of ``--workers`` single-threaded worker
processes by default, or the existing cluster at ``--scheduler``. Exit code
0 when every sequence mapped, 1 when the batch ran but some sequence failed
(its row and message are in the table and ``batch_summary.json``), 2 when
the batch could not run at all (bad arguments, no scheduler at that address,
an output folder that cannot be written) — as every subcommand's errors.
"""

from __future__ import annotations

import logging

EXIT_SOME_FAILED = 1


def add_arguments(parser) -> None:
    parser.add_argument("sources", nargs="+", metavar="SOURCE",
                        help="recording folders, .mcap files, spec .toml files or synthetic:SEED")
    parser.add_argument("--out", required=True, metavar="DIR",
                        help="output folder: one folder per sequence (as floorplan map writes) and batch_summary.json")
    parser.add_argument("--config", metavar="FILE", help="TOML overrides of the defaults, for every sequence")
    parser.add_argument("--camera", metavar="FILE", help="camera.json for recordings that have none")
    parser.add_argument("--every", type=int, default=1, metavar="N", help="use every N-th frame")
    parser.add_argument("--limit", type=int, metavar="N", help="use at most N frames of each sequence")
    parser.add_argument("--poses", choices=("odometry", "gt"), default="odometry",
                        help="camera poses from RGB-D odometry (default) or each source's ground truth")
    cluster = parser.add_mutually_exclusive_group()
    cluster.add_argument("--workers", type=int, default=2, metavar="N",
                         help="worker processes of the local Dask cluster, one sequence each at a time (default 2)")
    cluster.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                         help="use this running Dask scheduler and its workers instead of a local cluster")
    parser.add_argument("--timeout", type=float, default=10.0, metavar="S",
                        help="give up on reaching the scheduler, or on it having no worker, after S s (default 10)")


def run(args) -> int:
    from pathlib import Path

    from frame_parser.errors import InputError
    from mapper.batch import format_table, map_batch
    from mapper.cli.common import check_every_limit, load, prepare_out_dir

    check_every_limit(args)
    if args.workers < 1:
        raise InputError(f"--workers must be >= 1, got {args.workers}")
    if args.camera is not None and not Path(args.camera).is_file():
        raise InputError(f"{args.camera}: camera file not found")
    config = load(args)
    prepare_out_dir(args.out)  # before a cluster starts: a bad --out is one line at once

    def report(result) -> None:
        detail = (f"{result.frames} frames, {result.walls} walls, {result.rooms} rooms in {result.seconds:.1f} s"
                  if result.status == "ok" else result.error)
        print(f"batch: {result.name}: {result.status}: {detail}", flush=True)

    with _client(args) as client:
        batch = map_batch(args.sources, args.out, config, client, camera=args.camera, poses=args.poses,
                          every=args.every, limit=args.limit, on_result=report)
    print(format_table(batch))
    return EXIT_SOME_FAILED if batch.failed else 0


class _client:
    """A Dask client of the scheduler at ``--scheduler``, or of a new LocalCluster (closed on exit)."""

    def __init__(self, args) -> None:
        self.args = args
        self.cluster = None
        self.client = None

    def __enter__(self):
        import dask
        from distributed import Client, LocalCluster

        from frame_parser.errors import InputError

        if not logging.getLogger().isEnabledFor(logging.INFO):  # the scheduler's chatter only with -v
            logging.getLogger("distributed").setLevel(logging.WARNING)
        timeout = f"{self.args.timeout}s"
        if self.args.scheduler:
            _probe(self.args.scheduler, self.args.timeout)
            with dask.config.set({"distributed.comm.timeouts.connect": timeout}):
                self.client = Client(self.args.scheduler, timeout=timeout)
            try:
                self.client.wait_for_workers(1, timeout=self.args.timeout)
            except TimeoutError:
                self.client.close()
                raise InputError(f"{self.args.scheduler}: the scheduler has no worker "
                                 f"(none joined within {self.args.timeout:g} s)") from None
            return self.client
        # Single-threaded workers: one sequence per core; the maps share nothing, so processes, not threads.
        self.cluster = LocalCluster(n_workers=self.args.workers, threads_per_worker=1, processes=True,
                                    dashboard_address=None)
        self.client = Client(self.cluster)
        return self.client

    def __exit__(self, *exc) -> None:
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def _probe(address: str, timeout_s: float) -> None:
    """Connect to ``address`` and complete Dask's handshake within ``timeout_s``, or raise InputError.

    distributed bounds the TCP connect by its timeout but not the handshake after it, so a port that accepts
    and never answers (a stalled process, another service) would hang the Client for good; and a service that
    answers garbage can make it decode an absurd frame length (MemoryError).
    """
    import asyncio

    from distributed.comm import connect

    from frame_parser.errors import InputError

    async def handshake() -> None:
        comm = await asyncio.wait_for(connect(address, timeout=timeout_s), timeout_s)
        await comm.close()

    try:
        asyncio.run(handshake())
    except (asyncio.TimeoutError, TimeoutError):
        raise InputError(f"{address}: cannot reach the Dask scheduler (no answer within {timeout_s:g} s)") from None
    except MemoryError:  # a frame length read from another protocol's bytes
        raise InputError(f"{address}: cannot reach the Dask scheduler (it answered, but not as Dask)") from None
    except (OSError, ValueError) as error:  # refused, unresolvable, not an address
        raise InputError(f"{address}: cannot reach the Dask scheduler "
                         f"({type(error).__name__}: {' '.join(str(error).split())})") from None
