"""ingest/esahm.proto, the schema shipped for other languages, is the descriptor the code writes and expects;
the contract's own proto text (docs/spec/recording-format.md) declares the same messages."""

from __future__ import annotations

import re
from importlib.resources import files
from pathlib import Path

from google.protobuf import descriptor_pb2
from grpc_tools import protoc

from ingest.schema import EXPECTED_FIELDS, file_descriptor_set

ROOT = Path(__file__).resolve().parents[2]


def _compile(folder: Path, name: str, tmp_path: Path) -> descriptor_pb2.FileDescriptorProto:
    out = tmp_path / f"{name}.pb"
    assert protoc.main(["protoc", f"-I{folder}", f"--descriptor_set_out={out}", str(folder / name)]) == 0, name
    (compiled,) = descriptor_pb2.FileDescriptorSet.FromString(out.read_bytes()).file
    return compiled


def _code_descriptor() -> descriptor_pb2.FileDescriptorProto:
    (code,) = descriptor_pb2.FileDescriptorSet.FromString(file_descriptor_set()).file
    return code


def test_shipped_proto_compiles_to_the_codes_descriptor(tmp_path):
    shipped = files("ingest") / "esahm.proto"
    assert shipped.is_file(), "esahm.proto is package data of ingest"
    compiled = _compile(ROOT / "ingest", "esahm.proto", tmp_path)
    code = _code_descriptor()
    assert {m.name for m in compiled.message_type} == {name.rsplit(".", 1)[1] for name in EXPECTED_FIELDS}
    # the recordings name their file esahm/v1/blocks.proto; everything else must be equal
    compiled.name = code.name
    assert compiled == code


def test_the_contracts_proto_text_declares_the_same_messages(tmp_path):
    text = (ROOT / "docs" / "spec" / "recording-format.md").read_text(encoding="utf-8")
    (block,) = re.findall(r"```proto\n(.*?)```", text, flags=re.S)
    (tmp_path / "spec.proto").write_text(block, encoding="utf-8")
    compiled = _compile(tmp_path, "spec.proto", tmp_path)
    code = _code_descriptor()
    # the contract leaves packing to proto3's default (repeated scalars are packed); the code says it explicitly
    for descriptor in (compiled, code):
        descriptor.name = "esahm.proto"
        for message in descriptor.message_type:
            for field in message.field:
                field.ClearField("options")
    assert compiled == code
