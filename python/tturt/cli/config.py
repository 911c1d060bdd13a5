"""`tturt config`: migrate, show, check and document tturt-controller's configuration
(tturt.vehicle.config converts and documents)."""
from __future__ import annotations

import argparse
import os
from pathlib import Path

from ..vehicle.config import migrate_toml, reference_markdown
from .args import check_output_file


def _load(path: str | None, switching_policy: str | None):
    from .._ext import _node

    if path is None:  # the built-in defaults, as tturt-controller without --config
        if switching_policy is None:
            return _node.default_controller_config()
        return _node.parse_controller_config("", "<defaults>", switching_policy)
    return _node.load_controller_config(path, switching_policy)


def _read_text(path: str) -> str:
    from ..files.text import read_file_text

    return read_file_text(path, "TOML file")


def cmd_migrate(args) -> int:
    if args.out is not None:
        check_output_file(args.out, "--out")  # before the work
        out = Path(args.out)
        if out.resolve() == Path(args.file).resolve() or (
                out.exists() and Path(args.file).exists() and os.path.samefile(out, args.file)):
            raise ValueError(f"--out {args.out}: is the TOML file being migrated; give another file name, "
                             f"e.g. --out {Path(args.file).with_suffix('.yaml')}")
    text = _read_text(args.file)
    try:
        converted = migrate_toml(text, args.file)
    except ValueError as exc:
        if Path(args.file).suffix in (".yaml", ".yml") and "not valid TOML" in str(exc):
            raise ValueError(f"{exc} (a YAML configuration already? check it with "
                             f"`tturt config check {args.file}`)") from None
        raise
    if args.out is None:
        print(converted, end="")
    else:
        Path(args.out).write_text(converted)
        print(f"wrote {args.out}")
    return 0


def cmd_show(args) -> int:
    from .._ext import _node

    print(_node.format_controller_config(_load(args.file, args.switching_policy)), end="")
    return 0


def cmd_check(args) -> int:
    from .._ext import _node

    config = _load(args.file, args.switching_policy)
    _node.ControllerNode(config)  # what the daemon builds from it: its signing key file is read too
    signed = f", signed with {config.signing['key_file']}" if config.signing["key_file"] else ""
    print(f"{args.file}: ok ({config.switching_policy} policy, {config.rate:g} Hz{signed})")
    return 0


def _policy_names() -> list[str]:
    from .._ext import _core

    return [entry["name"] for entry in _core.switching_policies()]


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Registers `tturt config` (migrate, show, check) on the CLI's subparsers (each func
    returns the exit code)."""
    p = subparsers.add_parser(
        "config", help="tturt-controller's configuration: migrate a TOML file, show, check",
        description="tturt-controller's configuration files (YAML; template config/controller.yaml, every key "
                    "in docs/parameters.md).")
    sub = p.add_subparsers(dest="config_command", required=True)

    q = sub.add_parser("migrate", help="convert a TOML configuration (tturt before 0.2) to YAML",
                       description="Converts a tturt-controller TOML configuration (tturt before 0.2) to the YAML "
                                   "of the same configuration, every key written out with its unit and meaning. "
                                   "The values are checked as tturt-controller checks them.")
    q.add_argument("file", metavar="OLD.toml", help="the TOML configuration")
    q.add_argument("--out", metavar="NEW.yaml", default=None,
                   help="write the YAML here (not the TOML file itself) (default: print it)")
    q.set_defaults(func=cmd_migrate)

    policies = _policy_names()
    policy_help = (f"as tturt-controller --switching-policy: overrides controller.policy.name, one of "
                   f"{', '.join(policies)} (default: the file's)")
    q = sub.add_parser("show", help="print the effective configuration as YAML (tturt-controller --print-config)",
                       description="Prints the configuration tturt-controller runs with, as YAML: the file's "
                                   "values over the built-in defaults, every key with its unit and meaning.")
    q.add_argument("file", metavar="FILE", nargs="?", default=None,
                   help="YAML configuration (default: none, the built-in defaults)")
    q.add_argument("--switching-policy", metavar="NAME", choices=policies, default=None, help=policy_help)
    q.set_defaults(func=cmd_show)

    q = sub.add_parser("check", help="validate a YAML configuration as tturt-controller does",
                       description="Reads and validates a YAML configuration as tturt-controller --config does: "
                                   "prints 'FILE: ok (...)' and exits 0, or the first error and exits 2.")
    q.add_argument("file", metavar="FILE", help="YAML configuration")
    q.add_argument("--switching-policy", metavar="NAME", choices=policies, default=None, help=policy_help)
    q.set_defaults(func=cmd_check)

    q = sub.add_parser("reference", help="print the reference of every parameter file key (docs/parameters.md)",
                       description="Prints docs/parameters.md: every key of the scenario, vehicle and "
                                   "tturt-controller files, with its kind, default, unit and meaning, generated "
                                   "from the one description of each struct in the C++ core.")
    q.set_defaults(func=cmd_reference)
    return p


def cmd_reference(args) -> int:
    print(reference_markdown(), end="")
    return 0
