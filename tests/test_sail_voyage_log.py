"""The voyage MCAP is a finished file whatever stops the voyage."""

from __future__ import annotations

import json

import pytest
from mcap.reader import make_reader

from usvplan.sail.voyage_log import VoyageLog, voyage_file_name


def read(path):
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()  # needs the footer and summary: a finished file
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        msgs = [(c.topic, json.loads(m.data)) for _, c, m in reader.iter_messages()]
    return summary, meta, msgs


@pytest.mark.parametrize("error, status", [(RuntimeError("link lost"), "failed"),
                                           (KeyboardInterrupt(), "interrupted")])
def test_finished_after_an_error(tmp_path, error, status):
    path = tmp_path / voyage_file_name(0.0)
    assert path.name == "voyage-19700101-000000.mcap"
    with pytest.raises(type(error)), VoyageLog.create(path, metadata={"run": "x"}) as log:
        log.packet("leader", b"\xfd\x09\x00\x00")
        log.hold("hold", "link", "leader", "no heartbeat")
        raise error
    summary, meta, msgs = read(path)
    assert meta["usvplan.status"]["status"] == status
    assert [t for t, _ in msgs] == ["/mavlink/leader", "/voyage/holds"]
    assert msgs[0][1]["data"] == "/QkAAA=="  # base64 of the bytes as they came in
    assert not [p for p in tmp_path.iterdir() if p != path]  # no temporary left behind
