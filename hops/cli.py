"""Command ``bendform-hops``: the Hops server Grasshopper's Hops component calls (the only code of hops that prints).

    bendform-hops                       # http://127.0.0.1:5000; in Grasshopper, a Hops component's path:
                                        # http://127.0.0.1:5000/RunScenario (or /FormFindStrips, /ReadHistory)
    bendform-hops --port 5001 --runs hops-runs    # keep every solve's HDF5 file in hops-runs/

Each solve writes its run into a folder of its own under ``--runs`` (default: a temporary folder removed
when the server stops). Ctrl-C (or SIGTERM) stops the server. Exit codes: 0 stopped, 2 the address cannot be used.
"""

from __future__ import annotations

import argparse
import sys

LOOPBACK = ("127.0.0.1", "localhost", "::1")


def make_server(host: str, port: int, runs):
    """The HTTP server (not yet serving) of a :class:`hops.app.BendformHops` app writing under ``runs``:
    ghhops-server's own request handler bound to this app."""
    from http.server import ThreadingHTTPServer

    from ghhops_server.middlewares.hopsdefault import _HopsHTTPHandler

    from .app import BendformHops

    app = BendformHops(runs)
    handler = type("BendformHopsHandler", (_HopsHTTPHandler,), {"hops": app})
    server = ThreadingHTTPServer((host, port), handler)
    server.daemon_threads = True
    return server, app


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="bendform-hops", description="Serve bendform's Grasshopper Hops components "
                                "(RunScenario, FormFindStrips, ReadHistory) over HTTP. Units: metres.")
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1: this machine only)")
    p.add_argument("--port", type=int, default=5000, help="port (default 5000, Hops' usual; 0 picks a free one)")
    p.add_argument("--runs", metavar="DIR", help="folder the solves write their HDF5 files under (default: a "
                                                 "temporary folder, removed when the server stops)")
    p.add_argument("--verbose", action="store_true", help="log every request")
    args = p.parse_args(argv)
    if not 0 <= args.port <= 65535:
        p.error("--port must be 0 to 65535")

    import logging
    import shutil
    import tempfile

    from ghhops_server.logger import hlogger

    # ghhops-server sets the root logger to DEBUG when imported: requests and errors only
    logging.basicConfig(format="%(levelname)s %(name)s: %(message)s", level=logging.INFO, force=True)
    hlogger.setLevel(logging.INFO if args.verbose else logging.WARNING)

    runs = args.runs or tempfile.mkdtemp(prefix="bendform-hops-")
    try:
        server, app = make_server(args.host, args.port, runs)
    except OSError as e:
        print(f"error: cannot listen on {args.host}:{args.port}: {e.strerror or e}", file=sys.stderr)
        if not args.runs:
            shutil.rmtree(runs, ignore_errors=True)
        return 2
    host, port = server.server_address[:2]
    if args.host not in LOOPBACK:
        print(f"warning: listening on {args.host}: anyone who reaches port {port} can run scenarios and read files "
              f"on this machine", file=sys.stderr)
    names = sorted({c.name for c in app._components.values()})
    print(f"bendform Hops server on http://{host}:{port} (units: metres)", flush=True)
    for n in names:
        print(f"  http://{host}:{port}/{n}", flush=True)
    print(f"runs written under {runs}{'' if args.runs else ' (removed on exit)'}; Ctrl-C stops", flush=True)
    import signal

    def stop(signum, frame):  # a service manager's SIGTERM stops the server as Ctrl-C does
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, stop)
    app.warm()  # the first request from Grasshopper answers as fast as the next
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        print("stopped", flush=True)
    finally:
        server.server_close()
        if not args.runs:
            shutil.rmtree(runs, ignore_errors=True)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
