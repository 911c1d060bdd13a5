"""`tturt spy`: lcm-spy with the TTURT types."""
from __future__ import annotations

import os
import sys


def cmd_spy(args) -> int:
    from ..vehicle.daemons import spy

    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise ValueError("lcm-spy needs a display and DISPLAY is not set (use ssh -X, or run it on a desktop)")

    return spy(args.lcm_url)


def _add_spy_parser(sub) -> None:
    """`tturt spy`: lcm-spy with the TTURT types."""
    from ..vehicle.daemons import DEFAULT_LCM_URL

    p = sub.add_parser("spy", help="lcm-spy with the TTURT message types (needs a display)")
    p.add_argument("--lcm-url", default=DEFAULT_LCM_URL, help="default: %(default)s")
    p.set_defaults(func=cmd_spy)
