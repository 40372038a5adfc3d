"""`roomflow edit RUN_DIR_OR_SCENE.json`: serve the browser scene editor on loopback and print its URL."""

from __future__ import annotations

import argparse
import sys


def register(commands) -> None:
    parser = commands.add_parser("edit", help="open the browser scene editor on a run folder or a scene.json")
    parser.add_argument("target", metavar="RUN_DIR_OR_SCENE.json",
                        help="a `roomflow run` output folder (scene.json + its dense cloud) or a scene file")
    parser.add_argument("--cloud", help="a roomflow cloud .npy to draw (default: the run's dense cloud)")
    parser.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1)")
    parser.add_argument("--port", type=int, default=0, help="port (default 0: any free port)")
    parser.add_argument("--no-browser", action="store_true", help="only print the URL")
    parser.add_argument("--store", help="artifact store for Simulate (default: the run's store/)")
    parser.add_argument("--bus", metavar="NATS_URL", help="run Simulate's stages on the workers of this NATS bus")
    parser.set_defaults(func=cmd_edit)


def cmd_edit(args: argparse.Namespace) -> int:
    from roomflow.core.errors import InputError
    from roomflow.editor.app import STATIC_DIR
    from roomflow.editor.server import EditorServer, is_loopback
    from roomflow.editor.source import resolve_source

    if not (STATIC_DIR / "editor.js").is_file():
        raise InputError(f"the editor page is not built ({STATIC_DIR / 'editor.js'} is missing)",
                         hint="run `make web` (npm + esbuild) in the roomflow checkout")
    if args.bus and not args.store:
        raise InputError("--bus needs --store: the workers and the editor must share one artifact store",
                         hint="add --store s3+http://HOST:PORT/BUCKET (the workers' store)")
    source = resolve_source(args.target, cloud=args.cloud, store=args.store)
    server = EditorServer(source, host=args.host, port=args.port, bus_url=args.bus)
    if not is_loopback(args.host):
        print(f"roomflow edit: warning: listening on {args.host}, not loopback: anyone who can reach this "
              f"address and learns the token can edit the scene", file=sys.stderr, flush=True)
    print(f"roomflow edit: {server.url}", flush=True)
    if not args.no_browser:
        import webbrowser

        webbrowser.open(server.url)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    return 0
