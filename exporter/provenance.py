"""The metadata document of a version 3 blob: where the weights came from
(provenance) and, after the gate, the accuracy table.

    {"format": "hydra-metadata",
     "provenance": {"exporter": "hydra-rt 0.1.0", "family": "robomimic",
                    "checkpoint": "model.pth", "checkpoint_sha256": "<64 hex>",
                    "precision": {"stem": "f32", ...}, "date": "2026-12-23T13:05:00Z"},
     "accuracy": {<exporter/gate.py's table>}}           (accuracy: only after the gate)

Version 2 blobs stored the accuracy table itself as the document
(format "hydra-accuracy"); app/blob_metadata.cc reads both.
"""
import datetime
import hashlib
import os
import re

FORMAT = "hydra-metadata"
# Where the weights came from: a hydra-rt training checkpoint, an upstream
# checkpoint, a seeded preset or config, or a policy object handed to export_policy.
FAMILIES = ("hydra", "robomimic", "muse", "preset", "config", "python")

_VERSION_H = os.path.join(os.path.dirname(__file__), "..", "include", "hydra", "version.h")


def exporter_version():
    """"hydra-rt X.Y.Z", read from include/hydra/version.h (the one place it is written)."""
    with open(_VERSION_H) as f:
        m = re.search(r'#define HYDRA_VERSION_STRING "([^"]+)"', f.read())
    if not m:
        raise ValueError(f"{_VERSION_H}: no HYDRA_VERSION_STRING")
    return f"hydra-rt {m.group(1)}"


def file_sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def provenance(family, precision, checkpoint=None, date=None):
    """The provenance object: `family` one of FAMILIES, `precision` {group: option},
    `checkpoint` the source file (hashed) or None, `date` a UTC datetime (default now)."""
    if family not in FAMILIES:
        raise ValueError(f"provenance: unknown family {family!r} (one of {', '.join(FAMILIES)})")
    date = date or datetime.datetime.now(datetime.timezone.utc)
    out = {"exporter": exporter_version(), "family": family}
    if checkpoint is not None:
        out["checkpoint"] = os.path.basename(checkpoint)
        out["checkpoint_sha256"] = file_sha256(checkpoint)
    out["precision"] = dict(precision)
    out["date"] = date.strftime("%Y-%m-%dT%H:%M:%SZ")
    return out


def metadata_document(provenance_, accuracy=None):
    doc = {"format": FORMAT, "provenance": provenance_}
    if accuracy is not None:
        doc["accuracy"] = accuracy
    return doc


def accuracy_of(document):
    """The accuracy table of a blob's metadata document (either format), or None."""
    if document is None:
        return None
    if document.get("format") == FORMAT:
        return document.get("accuracy")
    return document  # version 2: the table is the document


def with_accuracy(document, accuracy):
    """`document` (a blob's metadata, maybe None or a version 2 table) with its
    accuracy table replaced; the provenance is kept."""
    if document is not None and document.get("format") == FORMAT:
        return {**document, "accuracy": accuracy}
    return {"format": FORMAT, "accuracy": accuracy}


def requantized_metadata(document, precision):
    """The metadata of a blob re-encoded in `precision`: the source's provenance
    with the new precision (None if it had none); its accuracy table is dropped."""
    if document is None or document.get("format") != FORMAT or "provenance" not in document:
        return None
    return metadata_document({**document["provenance"], "precision": dict(precision)})
