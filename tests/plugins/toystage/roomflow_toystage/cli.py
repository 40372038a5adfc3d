"""``roomflow toy``: a plugin's own CLI subcommand."""

from __future__ import annotations


def register(commands) -> None:
    parser = commands.add_parser("toy", help="say hello from the toy stage plugin")
    parser.add_argument("--name", default="room")
    parser.set_defaults(func=lambda args: print(f"toy plugin says hello to {args.name}") or 0)
