"""`tturt key new`: a signing key."""
from __future__ import annotations


def cmd_key_new(args) -> int:
    from ..vehicle.keys import new_key_file

    print(f"wrote {new_key_file(args.file)} (mode 600): give it to tturt-controller and tturt-sim with --key-file")
    return 0


def _add_key_parser(sub) -> None:
    """`tturt key new`: a signing key."""
    p = sub.add_parser("key", help="signing keys for signed messages (docs/signing.md)")
    key_sub = p.add_subparsers(dest="key_command", required=True)
    q = key_sub.add_parser("new", help="write a new random key (64 hex digits, mode 600); never overwrites a file")
    q.add_argument("file")
    q.set_defaults(func=cmd_key_new)
