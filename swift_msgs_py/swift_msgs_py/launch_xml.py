"""``swift-launch``: run a ROS 2 XML launch file where the ``ros2`` CLI is missing.

The subset the project's launch files use (docs/design.md, "Command line"): ``launch``,
``arg`` (name, default, description), ``let``, ``node`` (pkg, exec, name, namespace, output,
args, on_exit) with ``param`` (name/value or from=YAML file) and ``remap``, ``include`` with
``arg``, ``group``, the ``if``/``unless`` attributes, and the substitutions ``$(var)``,
``$(find-pkg-share)``, ``$(env)``. Anything else is refused with the element named, so a file
never half-runs. On a ROS 2 install ``ros2 launch`` runs the same files.

Each node is its own process; its output is prefixed ``[name]``; Ctrl-C or SIGTERM stops them
all (SIGINT, then SIGTERM, then SIGKILL), and a node that dies is reported with its exit code.
"""

from __future__ import annotations

import argparse
import ctypes
from dataclasses import dataclass, field
import importlib.metadata
import importlib.util
import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import threading
import time
import xml.etree.ElementTree as ET

from swift_msgs_py.discovery import discovery_defaults

_SUBST = re.compile(r'\$\(([^()$]*)\)')
_TRUE = ('true', '1', 'yes')
_FALSE = ('false', '0', 'no', '')
_KNOWN = {'launch', 'arg', 'let', 'node', 'param', 'remap', 'include', 'group'}


class LaunchError(ValueError):
    """A launch file that cannot run, with the file and element named."""


@dataclass
class NodeSpec:
    """One process to start."""

    name: str
    cmd: list[str]
    on_exit_shutdown: bool = False
    params: dict[str, str] = field(default_factory=dict)


def package_share(pkg: str) -> Path:
    """``$(find-pkg-share pkg)``: the ament index (a colcon install or ROS 2), else the
    package's source folder (an editable pip install, where launch/ sits beside the code)."""
    try:
        from ament_index_python.packages import (
            PackageNotFoundError,
            get_package_share_directory,
        )

        try:
            return Path(get_package_share_directory(pkg))
        except (PackageNotFoundError, OSError):  # not indexed, or AMENT_PREFIX_PATH unset
            pass
    except ImportError:
        pass
    spec = importlib.util.find_spec(pkg)
    if spec is not None:
        # the package's folder, or (run from the repository root) the source folder itself
        places = [Path(spec.origin).parent] if spec.origin else []
        places += [Path(p) for p in spec.submodule_search_locations or []]
        for place in places:
            for root in (place.resolve().parent, place.resolve()):
                if (root / 'package.xml').is_file() and root.name == pkg:
                    return root
    raise LaunchError(f'package {pkg!r} not found (not in AMENT_PREFIX_PATH, not installed)')


def executable(pkg: str, exe: str) -> list[str]:
    """The command that runs ``exe`` of ``pkg``: ``lib/<pkg>/<exe>`` of an ament prefix, else
    the package's console-script entry point run by this Python."""
    for prefix in filter(None, os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep)):
        path = Path(prefix) / 'lib' / pkg / exe
        if path.is_file() and os.access(path, os.X_OK):
            return [str(path)]
    try:
        eps = importlib.metadata.distribution(pkg).entry_points
    except importlib.metadata.PackageNotFoundError:
        raise LaunchError(f'package {pkg!r} is not installed') from None
    for ep in eps:
        if ep.group == 'console_scripts' and ep.name == exe:
            module, func = ep.value.split(':')
            code = f'import sys; from {module} import {func}; sys.exit({func}())'
            return [sys.executable, '-P', '-c', code]  # -P: not the cwd's folders first
    names = sorted(ep.name for ep in eps if ep.group == 'console_scripts')
    raise LaunchError(f'package {pkg!r} has no executable {exe!r} (it has {names})')


class LaunchFile:
    """A parsed launch file: the processes it starts for the given arguments."""

    def __init__(self, path: str | Path, args: dict[str, str] | None = None) -> None:
        self.nodes: list[NodeSpec] = []
        self.declared: dict[str, tuple[str | None, str]] = {}
        self._load(Path(path), dict(args or {}), top=True)

    def _load(self, path: Path, given: dict[str, str], top: bool = False) -> None:
        try:
            root = ET.parse(path).getroot()
        except FileNotFoundError:
            raise LaunchError(f'{path}: no such launch file') from None
        except ET.ParseError as exc:
            raise LaunchError(f'{path}: not valid XML ({exc})') from None
        if root.tag != 'launch':
            raise LaunchError(f'{path}: the root element must be <launch>, got <{root.tag}>')
        ctx: dict[str, str] = {}
        self._block(root, path, given, ctx, top)
        unused = set(given) - {n for n in ctx}
        if unused:
            raise LaunchError(f'{path}: no launch argument named {sorted(unused)}')

    def _block(self, el: ET.Element, path: Path, given: dict, ctx: dict, top: bool) -> None:
        for child in el:
            if child.tag not in _KNOWN or child.tag in ('launch', 'param', 'remap'):
                raise LaunchError(f'{path}: <{child.tag}> is not supported here')
            if not self._enabled(child, path, ctx):
                continue
            if child.tag == 'arg':
                name = self._req(child, 'name', path)
                default = child.get('default')
                if top:
                    self.declared[name] = (default, child.get('description', ''))
                if name in given:
                    ctx[name] = given[name]
                elif default is not None:
                    ctx[name] = self._sub(default, path, ctx)
                else:
                    raise LaunchError(f'{path}: launch argument {name!r} is required')
            elif child.tag == 'let':
                ctx[self._req(child, 'name', path)] = self._sub(
                    self._req(child, 'value', path), path, ctx
                )
            elif child.tag == 'group':
                self._block(child, path, given, dict(ctx), top)
            elif child.tag == 'include':
                file = Path(self._sub(self._req(child, 'file', path), path, ctx))
                args = {}
                for a in child:
                    if a.tag != 'arg':
                        raise LaunchError(f'{path}: <{a.tag}> inside <include> is not supported')
                    args[self._req(a, 'name', path)] = self._sub(
                        self._req(a, 'value', path), path, ctx
                    )
                self._load(file if file.is_absolute() else path.parent / file, args)
            else:
                self.nodes.append(self._node(child, path, ctx))

    def _enabled(self, el: ET.Element, path: Path, ctx: dict) -> bool:
        for attr, want in (('if', True), ('unless', False)):
            if attr in el.attrib:
                v = self._sub(el.get(attr), path, ctx).strip().lower()
                if v not in _TRUE + _FALSE:
                    raise LaunchError(f'{path}: {attr}="{el.get(attr)}" is {v!r}, not a boolean')
                if (v in _TRUE) != want:
                    return False
        return True

    def _node(self, el: ET.Element, path: Path, ctx: dict) -> NodeSpec:
        sub = lambda s: self._sub(s, path, ctx)  # noqa: E731
        pkg, exe = sub(self._req(el, 'pkg', path)), sub(self._req(el, 'exec', path))
        name = sub(el.get('name', exe))
        cmd = executable(pkg, exe) + sub(el.get('args', '')).split()
        ros = ['--ros-args', '-r', f'__node:={name}']
        ns = sub(el.get('namespace', ''))
        if ns:
            ros += ['-r', f'__ns:={ns if ns.startswith("/") else "/" + ns}']
        params = {}
        for c in el:
            if not self._enabled(c, path, ctx):
                continue
            if c.tag == 'param' and 'from' in c.attrib:
                ros += ['--params-file', sub(c.get('from'))]
            elif c.tag == 'param':
                key, value = sub(self._req(c, 'name', path)), sub(self._req(c, 'value', path))
                params[key] = value
                ros += ['-p', f'{key}:={value if value else repr("")}']
            elif c.tag == 'remap':
                ros += [
                    '-r',
                    f'{sub(self._req(c, "from", path))}:={sub(self._req(c, "to", path))}',
                ]
            else:
                raise LaunchError(f'{path}: <{c.tag}> inside <node> is not supported')
        on_exit = el.get('on_exit', '')
        if on_exit not in ('', 'shutdown'):
            raise LaunchError(f'{path}: on_exit={on_exit!r} is not supported (only shutdown)')
        return NodeSpec(name, cmd + ros, on_exit == 'shutdown', params)

    @staticmethod
    def _req(el: ET.Element, attr: str, path: Path) -> str:
        if attr not in el.attrib:
            raise LaunchError(f'{path}: <{el.tag}> needs the attribute {attr!r}')
        return el.get(attr)

    @staticmethod
    def _sub(text: str, path: Path, ctx: dict) -> str:
        def one(m: re.Match) -> str:
            parts = m.group(1).split()
            if not parts:
                raise LaunchError(f'{path}: empty substitution in {text!r}')
            kind, rest = parts[0], parts[1:]
            if kind == 'var' and len(rest) == 1:
                if rest[0] not in ctx:
                    raise LaunchError(f'{path}: $(var {rest[0]}) is not defined')
                return ctx[rest[0]]
            if kind == 'find-pkg-share' and len(rest) == 1:
                return str(package_share(rest[0]))
            if kind == 'env' and len(rest) in (1, 2):
                value = os.environ.get(rest[0], rest[1] if len(rest) == 2 else None)
                if value is None:
                    raise LaunchError(f'{path}: environment variable {rest[0]} is not set')
                return value
            raise LaunchError(f'{path}: substitution $({m.group(1)}) is not supported')

        prev = None
        while prev != text:
            prev, text = text, _SUBST.sub(one, text)
        return text


def _die_with_parent() -> None:  # runs in the child before exec
    os.setpgrp()  # our own group: a terminal's Ctrl-C reaches the launcher only, once
    try:
        ctypes.CDLL('libc.so.6', use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except OSError:
        pass


class Launcher:
    """Starts the processes of a :class:`LaunchFile` and supervises them."""

    def __init__(self, launch: LaunchFile, out=sys.stdout) -> None:
        self.launch = launch
        self.out = out
        self.procs: dict[str, subprocess.Popen] = {}
        self._lock = threading.Lock()
        self._stop = threading.Event()

    def _print(self, line: str) -> None:
        with self._lock:
            self.out.write(line + '\n')
            self.out.flush()

    def _pump(self, name: str, stream) -> None:
        for raw in iter(stream.readline, b''):
            self._print(f'[{name}] {raw.decode(errors="replace").rstrip()}')

    def start(self) -> None:
        """Start every node."""
        env = dict(os.environ)
        discovery_defaults(env)
        env['PYTHONUNBUFFERED'] = '1'
        seen: dict[str, int] = {}
        for spec in self.launch.nodes:
            seen[spec.name] = seen.get(spec.name, 0) + 1
            label = spec.name if seen[spec.name] == 1 else f'{spec.name}-{seen[spec.name]}'
            p = subprocess.Popen(
                spec.cmd,
                stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT,
                env=env,
                preexec_fn=_die_with_parent,
            )
            self.procs[label] = p
            threading.Thread(target=self._pump, args=(label, p.stdout), daemon=True).start()
            self._print(f'[swift-launch] started {label} [pid {p.pid}]')

    def stop(self, timeout_s: float = 5.0) -> None:
        """SIGINT to every live node, then SIGTERM, then SIGKILL."""
        for sig, wait_s in (
            (signal.SIGINT, timeout_s),
            (signal.SIGTERM, 2.0),
            (signal.SIGKILL, 2.0),
        ):
            live = [p for p in self.procs.values() if p.poll() is None]
            if not live:
                return
            for p in live:
                try:
                    p.send_signal(sig)
                except ProcessLookupError:
                    pass
            deadline = time.monotonic() + wait_s
            for p in live:
                try:
                    p.wait(max(0.0, deadline - time.monotonic()))
                except subprocess.TimeoutExpired:
                    pass

    def run(self) -> int:
        """Start, then supervise until every node exited or a signal came; exit status."""
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda *_: self._stop.set())
        self.start()
        reported: set[str] = set()
        failed = False
        while not self._stop.is_set():
            for label, p in self.procs.items():
                code = p.poll()
                if code is None or label in reported:
                    continue
                reported.add(label)
                spec = self.launch.nodes[list(self.procs).index(label)]
                if code == 0:
                    self._print(f'[swift-launch] {label} finished cleanly [pid {p.pid}]')
                else:
                    failed = True
                    self._print(f'[swift-launch] {label} died [pid {p.pid}, exit code {code}]')
                if spec.on_exit_shutdown:
                    self._print(f'[swift-launch] {label} exited: shutting down')
                    self._stop.set()
            if len(reported) == len(self.procs):
                break
            self._stop.wait(0.1)
        self.stop()
        for label, p in self.procs.items():
            if label not in reported:
                code = p.returncode
                how = 'finished cleanly' if code == 0 else f'stopped with exit code {code}'
                self._print(f'[swift-launch] {label} {how} [pid {p.pid}]')
        return 1 if failed else 0


def _parse_args(argv: list[str]) -> tuple[argparse.Namespace, dict[str, str]]:
    parser = argparse.ArgumentParser(
        prog='swift-launch',
        description=(
            'Run a ROS 2 XML launch file where the ros2 CLI is missing (the subset the '
            "project's launch files use). The graph's topics, services and parameters: "
            'docs/design.md.'
        ),
    )
    parser.add_argument('file', help='a .launch.xml file, or PACKAGE FILE to find it in share/')
    parser.add_argument('more', nargs='*', help='launch arguments name:=value')
    parser.add_argument('--show-args', action='store_true', help='list the arguments and exit')
    ns = parser.parse_args(argv)
    words = list(ns.more)
    if words and ':=' not in words[0] and not ns.file.endswith('.xml'):
        ns.file = str(package_share(ns.file) / 'launch' / words.pop(0))
    args = {}
    for w in words:
        if ':=' not in w:
            raise LaunchError(f'launch argument {w!r} must be name:=value')
        k, v = w.split(':=', 1)
        args[k] = v
    return ns, args


def main(argv: list[str] | None = None) -> int:
    """``swift-launch FILE [name:=value ...]`` (or ``swift-launch PACKAGE FILE ...``)."""
    try:
        ns, args = _parse_args(sys.argv[1:] if argv is None else argv)
        launch = LaunchFile(ns.file, args)
    except LaunchError as exc:
        print(f'swift-launch: {exc}', file=sys.stderr)
        return 2
    if ns.show_args:
        for name, (default, desc) in launch.declared.items():
            d = 'required' if default is None else f'default {default!r}'
            print(f'{name} ({d}): {desc}')
        return 0
    return Launcher(launch).run()


if __name__ == '__main__':
    raise SystemExit(main())
