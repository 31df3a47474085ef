"""ROS 2 packaging: package.xml format 3, ament_python layout, console scripts, launch file."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest
from catkin_pkg.package import parse_package

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ["pneu_msgs_py", "pneu_sim", "pneu_master", "pneu_slave", "pneu_channel"]


@pytest.mark.parametrize("name", PACKAGES)
def test_package_xml_is_valid_format_3(name: str) -> None:
    pkg = parse_package(ROOT / "src" / name / "package.xml")
    pkg.validate()
    assert pkg.name == name and pkg.package_format == 3
    assert [e.content for e in pkg.exports if e.tagname == "build_type"] == ["ament_python"]


ROSDEP_KEYS = {"numpy": "python3-numpy", "scipy": "python3-scipy", "yaml": "python3-yaml",
               "matplotlib": "python3-matplotlib", "numba": "python3-numba", "serial": "python3-serial",
               "rosbags": "python3-rosbags-pip", "mcap": "python3-mcap-pip", "foxglove": "python3-foxglove-sdk-pip",
               "rclpy": "rclpy", "rcl_interfaces": "rcl_interfaces", "lifecycle_msgs": "lifecycle_msgs",
               "launch": "launch", "launch_ros": "launch_ros", "ament_index_python": "ament_index_python",
               "distributed": "python3-dask-distributed-pip", "dask": "python3-dask-distributed-pip",
               "pyarrow": "python3-pyarrow-pip"}
"""The rosdep key of each third-party module the packages import (the ``-pip`` ones: deploy/rosdep.yaml)."""


def _imports(name: str) -> set[str]:
    import sys

    found = set()
    for path in (ROOT / "src" / name).rglob("*.py"):
        if ".egg-info" in str(path):
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                found |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                found.add(node.module.split(".")[0])
    return {m for m in found if m not in sys.stdlib_module_names and m not in ("setuptools", name)}


@pytest.mark.parametrize("name", PACKAGES)
def test_package_xml_declares_every_import_for_rosdep(name: str) -> None:
    """``rosdep install --from-paths src`` installs what the code imports: every third-party module (also one
    imported inside a function) and, for pneu_msgs_py, the message packages of the topic contract, each under
    its rosdep key; the keys rosdep's lists lack are defined in deploy/rosdep.yaml."""
    import yaml

    declared = {d.name for d in parse_package(ROOT / "src" / name / "package.xml").exec_depends}
    wanted = set()
    for module in _imports(name):
        if module in PACKAGES:
            wanted.add(module)
        else:
            assert module in ROSDEP_KEYS, f"{name} imports {module}: give it a rosdep key here"
            wanted.add(ROSDEP_KEYS[module])
    if name == "pneu_msgs_py":
        from pneu_msgs_py.topics import DIAGNOSTICS_TOPIC, TOPICS

        wanted |= {s.ros_type.split("/")[0] for s in (*TOPICS.values(), DIAGNOSTICS_TOPIC)} | {"builtin_interfaces"}
    assert wanted <= declared, f"{name}/package.xml lacks {sorted(wanted - declared)}"
    ours = yaml.safe_load((ROOT / "deploy" / "rosdep.yaml").read_text())
    for key in declared:
        if key.endswith("-pip"):
            assert set(ours[key]) >= {"ubuntu", "debian"}, key


@pytest.mark.parametrize("name", PACKAGES)
def test_ament_python_layout(name: str) -> None:
    base = ROOT / "src" / name
    assert (base / "resource" / name).is_file()
    assert (base / name / "__init__.py").is_file()
    assert f"script_dir=$base/lib/{name}" in (base / "setup.cfg").read_text()
    setup = (base / "setup.py").read_text()
    assert f"package_name = '{name}'" in setup and "ament_index/resource_index/packages" in setup


def test_no_dependency_cycle() -> None:
    deps = {}
    for name in PACKAGES:
        pkg = parse_package(ROOT / "src" / name / "package.xml")
        deps[name] = {d.name for d in pkg.exec_depends + pkg.build_depends} & set(PACKAGES)

    def visit(n: str, stack: tuple[str, ...]) -> None:
        assert n not in stack, f"cycle {stack + (n,)}"
        for d in deps[n]:
            visit(d, stack + (n,))

    for n in PACKAGES:
        visit(n, ())


@pytest.mark.parametrize("name, module", [("pneu_master", "pneu_master.node"), ("pneu_slave", "pneu_slave.node"),
                                          ("pneu_channel", "pneu_channel.node")])
def test_node_console_scripts_point_at_main(name: str, module: str) -> None:
    import importlib

    setup = (ROOT / "src" / name / "setup.py").read_text()
    assert f"'{name} = {module}:main'" in setup
    assert callable(importlib.import_module(module).main)


@pytest.mark.parametrize("name", ["pneu_master", "pneu_slave", "pneu_channel", "pneu_recorder"])
def test_node_commands_are_on_the_path_after_activate_and_answer_help(name: str) -> None:
    """``. .venv/bin/activate && pneu_slave --help``, as a user types it: the console script is found on the
    PATH, answers with its usage and every parameter it declares, exit 0, and starts no node."""
    import os
    import subprocess

    activate = ROOT / ".venv" / "bin" / "activate"
    if not activate.exists():
        pytest.skip("no .venv here (bash scripts/dev.sh setup makes it)")
    env = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV", "PYTHONPATH")}
    env["PATH"] = "/usr/local/bin:/usr/bin:/bin"
    res = subprocess.run(["bash", "-c", f". {activate} && command -v {name} && {name} --help"], capture_output=True,
                         text=True, timeout=60, env=env, cwd="/")
    assert res.returncode == 0, res.stderr[-2000:]
    where, _, text = res.stdout.partition("\n")
    assert where.startswith(str(ROOT / ".venv" / "bin"))
    assert text.startswith(f"usage: {name} [-h] [--ros-args")
    for spec in _declared()[name].values():
        assert f"\n  {spec.name} (" in text, spec.name


def test_launch_file_starts_the_graph() -> None:
    path = ROOT / "src" / "pneu_sim" / "launch" / "teleop.launch.py"
    tree = ast.parse(path.read_text())
    funcs = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    assert "generate_launch_description" in funcs
    text = path.read_text()
    # Each node of the map (pneu_sim.config.node_params.NODES) is its package's console script; what each gets is
    # compared with the orchestrator's in tests/pneu_sim/test_sim_node_params.py.
    from pneu_sim.config.node_params import NODES

    assert set(NODES) == {"pneu_master", "pneu_slave", "pneu_channel"}
    assert "Node(package=name, executable=name, name=name" in text and "for name in NODES" in text
    assert '"ros2", "bag", "record", "-s", "mcap"' in text
    assert "launch/teleop.launch.py" in (ROOT / "src" / "pneu_sim" / "setup.py").read_text()


def _declared() -> dict[str, dict]:
    from pneu_channel.node import ChannelNode
    from pneu_master.node import MasterNode
    from pneu_msgs_py.recorder import RecorderNode
    from pneu_slave.node import SlaveNode

    return {"pneu_master": {p.name: p for p in MasterNode.PARAMETERS},
            "pneu_slave": {p.name: p for p in SlaveNode.PARAMETERS},
            "pneu_channel": {p.name: p for p in ChannelNode.PARAMETERS},
            "pneu_recorder": {p.name: p for p in RecorderNode.PARAMETERS}}


def test_teleop_parameter_file_matches_the_nodes() -> None:
    """params/teleop.yaml lists every parameter each node declares, with the declared default and type
    (the file is what the orchestrator and the launch file pass; the declaration is what rclpy enforces)."""
    import yaml

    doc = yaml.safe_load((ROOT / "params" / "teleop.yaml").read_text())
    declared = _declared()
    assert set(doc) == set(declared)
    for node, specs in declared.items():
        given = doc[node]["ros__parameters"]
        assert set(given) == set(specs), node
        for key, value in given.items():
            assert type(value) is type(specs[key].default) and value == specs[key].default, (node, key)


def test_ros_wheels_are_pinned() -> None:
    """ROS 2 Jazzy from PyPI, exact versions, with the RMW (without it `import rclpy` fails)."""
    lines = [x.strip() for x in (ROOT / "requirements-ros.txt").read_text().splitlines()
             if x.strip() and not x.startswith("#")]
    assert lines == ["ros-jazzy-rclpy[fastrtps]==7.1.6", "ros-jazzy-common-interfaces==5.3.6"]
    assert "cyclonedds" not in (ROOT / "requirements.txt").read_text()
    assert "requirements-ros.txt" in (ROOT / "scripts" / "dev.sh").read_text()


def test_only_the_middleware_module_imports_rclpy() -> None:
    """Node code never imports rclpy; pneu_msgs_py.middleware is the one place, with its seam on rclpy's private
    API (pneu_msgs_py.rclpy_internals)."""
    offenders = []
    for path in (ROOT / "src").rglob("*.py"):
        if path.name in ("middleware.py", "rclpy_internals.py") and path.parent.name == "pneu_msgs_py":
            continue
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            if any(n.split(".")[0] in ("rclpy", "rcl_interfaces", "sensor_msgs", "std_msgs") for n in names):
                offenders.append(str(path.relative_to(ROOT)))
    assert not offenders, offenders


def test_shipped_fastdds_profile_is_the_default() -> None:
    """params/fastdds_localhost.xml is what pneu_msgs_py.fastdds makes for loopback, and keeps to it."""
    from pneu_msgs_py.fastdds import profile_xml

    text = (ROOT / "params" / "fastdds_localhost.xml").read_text()
    assert text == profile_xml()
    assert "<address>127.0.0.1</address></interfaceWhiteList>" in text and "SHM" not in text
    assert "<useBuiltinTransports>false</useBuiltinTransports>" in text and "Multicast" not in text and "239." not in text
