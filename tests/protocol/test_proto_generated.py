"""The committed *_pb2 modules are exactly what the .proto files generate, and the runtime pin
in pyproject.toml is new enough for them."""

from __future__ import annotations

import ast
import re
import tomllib
from pathlib import Path

import pytest
from google.protobuf import descriptor_pb2

pytest.importorskip("grpc_tools", reason="grpcio-tools (a dev dependency) regenerates the code")

from framework.protocol.proto import generate  # noqa: E402  (after the skip on purpose)
from tests.paths import REPOSITORY

_VERSION_LINE = re.compile(r"^# Protobuf Python Version: (\S+)$", re.MULTILINE)
_SERIALIZED = re.compile(r"AddSerializedFile\((b'.*?')\)\n", re.DOTALL)


@pytest.fixture(scope="module")
def regenerated(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("generated")
    generate.generate(out)
    return out


def _gencode_version(text: str) -> tuple[int, ...]:
    found = _VERSION_LINE.search(text)
    assert found, "generated module lacks its '# Protobuf Python Version' line"
    return tuple(int(part) for part in found.group(1).split("."))


def _descriptor(text: str) -> descriptor_pb2.FileDescriptorProto:
    found = _SERIALIZED.search(text)
    assert found, "generated module lacks its serialized descriptor"
    return descriptor_pb2.FileDescriptorProto.FromString(ast.literal_eval(found.group(1)))


def _committed(name: str) -> str:
    path = generate.PROTO_DIR / name
    assert path.exists(), f"{path} is missing: run `make proto` and commit the result"
    return path.read_text()


@pytest.mark.parametrize("name", [n for n in generate.generated_names() if n.endswith(".py")])
def test_committed_schema_matches_the_proto_file(regenerated, name):
    # Holds whatever protoc version is installed: compares what the schema says, not the text.
    assert _descriptor(_committed(name)) == _descriptor((regenerated / name).read_text()), (
        f"{name} is stale: run `make proto` and commit the result")


@pytest.mark.parametrize("name", generate.generated_names())
def test_committed_module_is_byte_identical_to_a_regeneration(regenerated, name):
    committed = _committed(name)
    fresh = (regenerated / name).read_text()
    if name.endswith(".py") and _gencode_version(committed) != _gencode_version(fresh):
        pytest.skip(f"installed protoc generates for protobuf {_gencode_version(fresh)}, the "
                    f"committed code is for {_gencode_version(committed)}")
    assert committed == fresh, f"{name} is stale: run `make proto` and commit the result"


def test_runtime_pin_is_at_least_the_gencode_version():
    dependencies = tomllib.loads((REPOSITORY / "pyproject.toml").read_text())["project"][
        "dependencies"]
    (pin,) = [dep for dep in dependencies if re.match(r"protobuf\b", dep)]
    lower = re.search(r">=\s*([\d.]+)", pin)
    assert lower, f"pyproject pins {pin!r} without a lower bound"
    floor = tuple(int(part) for part in lower.group(1).split("."))
    for name in generate.generated_names():
        if name.endswith(".py"):
            needed = _gencode_version(_committed(name))
            assert floor >= needed, (f"{name} needs protobuf >= {'.'.join(map(str, needed))}, "
                                     f"pyproject allows {pin!r}")
