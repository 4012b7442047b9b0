"""The source tree's packages, and what each side's image installs, from the service manifests.

A side installs its services (with the extras their manifests name) and every workspace
package those depend on, and nothing else: the robot image, the slim-install test and the
compose checks all ask ``install_set`` rather than keep their own lists.
"""

from __future__ import annotations

import glob
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path

from hyperpalm_runtime.manifest import GROUP, ServiceManifest, Side

_REQ = re.compile(r"^\s*([A-Za-z0-9_.-]+)\s*(?:\[([^\]]*)\])?")


def _requirement(spec: str) -> tuple[str, tuple[str, ...]]:
    """A requirement's normalised name and its extras."""
    m = _REQ.match(spec)
    if m is None:
        raise ValueError(f"cannot read requirement {spec!r}")
    extras = tuple(e.strip() for e in (m[2] or "").split(",") if e.strip())
    return m[1].lower().replace("_", "-"), extras


@dataclass(frozen=True)
class Member:
    """One workspace package: its distribution name, folder and first-party requirements."""

    name: str
    path: str
    requires: tuple[tuple[str, tuple[str, ...]], ...]
    extras: dict[str, tuple[tuple[str, tuple[str, ...]], ...]]
    services: tuple[str, ...]
    """Names it registers under the ``hyperpalm.services`` entry-point group."""


def members(root: Path) -> dict[str, Member]:
    """Every workspace member of the tree at ``root``, by distribution name."""
    workspace = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["uv"]["workspace"]
    found: dict[str, Member] = {}
    for pattern in workspace["members"]:
        for folder in sorted(glob.glob(str(root / pattern))):
            pyproject = Path(folder) / "pyproject.toml"
            if not pyproject.is_file():
                continue
            project = tomllib.loads(pyproject.read_text())["project"]
            found[project["name"]] = Member(
                name=project["name"],
                path=str(Path(folder).relative_to(root)),
                requires=tuple(_requirement(r) for r in project.get("dependencies", [])),
                extras={
                    k: tuple(_requirement(r) for r in v)
                    for k, v in project.get("optional-dependencies", {}).items()
                },
                services=tuple(project.get("entry-points", {}).get(GROUP, {})),
            )
    return found


def member_of(service: ServiceManifest, found: dict[str, Member]) -> Member:
    """The workspace package that registers ``service``'s manifest."""
    owners = [m for m in found.values() if service.name in m.services]
    if len(owners) != 1:
        raise LookupError(f"{service.name}: registered by {[m.name for m in owners]}")
    return owners[0]


def install_set(
    root: Path, side: Side, services: tuple[ServiceManifest, ...], also: tuple[str, ...] = ()
) -> set[str]:
    """What an image of ``side`` installs: ``path`` or ``path[extra,...]`` per package; ``also``
    names further workspace packages (the operator PC's tools)."""
    found = members(root)
    wanted: dict[str, set[str]] = {}
    stack: list[tuple[str, tuple[str, ...]]] = [
        (member_of(s, found).name, s.extras) for s in services if s.side == side
    ]
    stack += [(name, ()) for name in also]
    while stack:
        name, extras = stack.pop()
        if name not in found:
            continue  # not first-party: the resolver's business
        known = name in wanted
        new = set(extras) - wanted.setdefault(name, set())
        if known and not new:
            continue
        wanted[name] |= set(extras)
        member = found[name]
        stack.extend(member.requires)
        for extra in extras:
            stack.extend(member.extras[extra])
    direct = {member_of(s, found).name: set(s.extras) for s in services if s.side == side}
    out: set[str] = set()
    for name in wanted:
        # Extras are written where the manifest asks for them; a library's extras follow
        # from the services' requirements, as the resolver reads them.
        asked = direct.get(name, set())
        path = found[name].path
        out.add(f"{path}[{','.join(sorted(asked))}]" if asked else path)
    return out


def normalise(arg: str) -> str:
    """``'./services/x[b,a]'`` as ``install_set`` writes it: ``services/x[a,b]``."""
    arg = arg.strip("'\"").removeprefix("./").rstrip("/")
    m = re.fullmatch(r"([^\[]+)(?:\[([^\]]*)\])?", arg)
    if m is None or not m[2]:
        return arg
    return f"{m[1]}[{','.join(sorted(e.strip() for e in m[2].split(',')))}]"


def image_installs(dockerfile: str) -> set[str]:
    """The local packages a Dockerfile's ``uv pip install`` lines install, normalised."""
    text = dockerfile.replace("\\\n", " ")
    out: set[str] = set()
    for line in re.findall(r"^RUN\s+uv pip install\s+(.*)$", text, re.M):
        for arg in line.split():
            if not arg.startswith("-") and arg.strip("'\"").startswith("./"):
                out.add(normalise(arg))
    return out
