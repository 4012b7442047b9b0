"""``hyperpalm param``: read and set a running service's settings, and save them to the config.

hyperpalm param list SERVICE              every setting, live ones marked
hyperpalm param get SERVICE [NAME]        one value (or all)
hyperpalm param set SERVICE NAME VALUE    VALUE as JSON (a bare word is a string)
hyperpalm param save SERVICE [--config F] the live settings into F's [SERVICE] section
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from hyperpalm_runtime.config_file import config_path, save_section
from hyperpalm_runtime.params import ParamClient
from hyperpalm_schemas import ParamReply


def parse_value(text: str) -> Any:
    """JSON if it parses (numbers, true/false, lists, quoted strings), else the text itself."""
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def _show(reply: ParamReply, marked: bool) -> None:
    width = max((len(n) for n in reply.values_json), default=0)
    for name, value in reply.values_json.items():
        live = "  (live)" if marked and name in reply.live else ""
        print(f"{name:<{width}}  {value}{live}")


def cmd_param(args: argparse.Namespace) -> int:
    from hyperpalm_runtime.settings import RuntimeSettings
    from hyperpalm_runtime.zenoh_bus import ZenohBus

    bus = ZenohBus(RuntimeSettings())
    try:
        client = ParamClient(bus, source="hyperpalm-param")
        if args.action == "set":
            if args.name is None or args.value is None:
                print("usage: hyperpalm param set SERVICE NAME VALUE", file=sys.stderr)
                return 2
            reply = client.set(args.service, args.name, parse_value(args.value), args.timeout)
        else:
            name = args.name if args.action == "get" else ""
            reply = client.get(args.service, name or "", args.timeout)
    finally:
        bus.close()
    if reply is None:
        print(f"{args.service}: no answer (is it running on robot {bus.robot!r}?)", file=sys.stderr)
        return 1
    if not reply.ok:
        print(f"{args.service}: {reply.error}", file=sys.stderr)
        return 1
    if args.action == "save":
        path = config_path(args.config)
        live = {n: json.loads(v) for n, v in reply.values_json.items() if n in reply.live}
        save_section(path, args.service, live)
        print(f"saved {len(live)} live settings of {args.service} to [{args.service}] in {path}")
        return 0
    _show(reply, marked=args.action == "list")
    return 0


def add_parser(sub: Any) -> None:
    p = sub.add_parser(
        "param",
        help="read or set a running service's settings (set: live settings only), or save them",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("action", choices=["list", "get", "set", "save"])
    p.add_argument("service")
    p.add_argument("name", nargs="?")
    p.add_argument("value", nargs="?", help='JSON (2.5, true, [1, 2], "text"); else a string')
    p.add_argument("--config", default=None, help="save: the TOML file (default $HYPERPALM_CONFIG)")
    p.add_argument("--timeout", type=float, default=2.0)
    p.set_defaults(func=cmd_param)
