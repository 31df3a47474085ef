"""ROS 2 packaging: package.xml format 3, ament_python layout, console scripts, launch file."""
from __future__ import annotations

import ast
import re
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


def test_launch_file_starts_the_graph() -> None:
    path = ROOT / "src" / "pneu_sim" / "launch" / "teleop.launch.py"
    tree = ast.parse(path.read_text())
    funcs = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    assert "generate_launch_description" in funcs
    text = path.read_text()
    for pkg in ("pneu_master", "pneu_slave", "pneu_channel"):
        assert re.search(rf'package="{pkg}", executable="{pkg}"', text)
    assert '"ros2", "bag", "record", "-s", "mcap"' in text
    assert "launch/teleop.launch.py" in (ROOT / "src" / "pneu_sim" / "setup.py").read_text()


def test_shipped_cyclonedds_config_is_the_default() -> None:
    from pneu_msgs_py.dds_backend import LOCALHOST_CONFIG

    assert (ROOT / "params" / "cyclonedds_localhost.xml").read_text().strip() == LOCALHOST_CONFIG.strip()


def test_teleop_parameter_file_matches_the_nodes() -> None:
    """Every key of params/teleop.yaml is a parameter its node declares (a node refuses unknown ones)."""
    import yaml

    doc = yaml.safe_load((ROOT / "params" / "teleop.yaml").read_text())
    sources = {"pneu_master": "src/pneu_master/pneu_master/node.py", "pneu_slave": "src/pneu_slave/pneu_slave/node.py",
               "pneu_channel": "src/pneu_channel/pneu_channel/node.py",
               "pneu_recorder": "src/pneu_msgs_py/pneu_msgs_py/recorder.py"}
    assert set(doc) == set(sources)
    for node, path in sources.items():
        text = (ROOT / path).read_text()
        declared = ast.literal_eval(re.search(r"p\.declare\((\{.*?\})\)", text, re.S).group(1))
        assert set(doc[node]["ros__parameters"]) == set(declared), node
        for key, value in doc[node]["ros__parameters"].items():
            assert type(value) is type(declared[key]), (node, key)
