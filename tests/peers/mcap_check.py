#!/usr/bin/env python3
"""Reads a brswarm MCAP recording with the official `mcap` package (a reader we did not
write) and prints a JSON report on stdout:

- every schema (name, encoding) and channel (topic, schema name, message encoding);
- per channel the messages counted by iterating the file and the summary's statistics;
- every protobuf channel decoded with Foxglove's schemas through `mcap-protobuf-support`
  (SceneUpdate / FrameTransforms field sanity checks), every JSON channel validated against
  its JSON Schema with `jsonschema`.

Exits 1 (with the reason on stderr) when a message fails to decode or validate.
Usage: mcap_check.py FILE.mcap
"""
import json
import sys
from collections import Counter

import jsonschema
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory


def main(path):
    report = {"schemas": [], "channels": {}, "decoded": Counter(), "validated": Counter(),
              "scene_entities": Counter(), "transforms": 0, "messages": 0, "metadata": [],
              "attachments": []}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        if summary is None:
            print(f"{path}: no summary (unfinished file)", file=sys.stderr)
            return 1
        stats = summary.statistics.channel_message_counts if summary.statistics else {}
        for s in summary.schemas.values():
            report["schemas"].append({"id": s.id, "name": s.name, "encoding": s.encoding})
        validators = {}
        for c in summary.channels.values():
            schema = summary.schemas.get(c.schema_id)
            report["channels"][c.topic] = {
                "schema": schema.name if schema else "",
                "schema_encoding": schema.encoding if schema else "",
                "message_encoding": c.message_encoding,
                "count": 0,
                "summary_count": stats.get(c.id, 0),
            }
            if c.message_encoding == "json" and schema is not None:
                validators[c.id] = jsonschema.Draft202012Validator(json.loads(schema.data))
        protobuf_topics = [c.topic for c in summary.channels.values() if c.message_encoding == "protobuf"]
        for schema, channel, message in reader.iter_messages():
            report["messages"] += 1
            report["channels"][channel.topic]["count"] += 1
            if channel.message_encoding == "json":
                try:
                    validators[channel.id].validate(json.loads(message.data))
                except Exception as e:  # noqa: BLE001 - report any validation failure
                    print(f"{channel.topic} seq {message.sequence}: JSON Schema validation failed: {e}", file=sys.stderr)
                    return 1
                report["validated"][channel.topic] += 1
        if protobuf_topics:
            decoded_iter = reader.iter_decoded_messages(topics=protobuf_topics)
            while True:
                try:
                    schema, channel, message, decoded = next(decoded_iter)
                except StopIteration:
                    break
                except Exception as e:  # noqa: BLE001 - report any decoder failure
                    print(f"protobuf decode failed: {e}", file=sys.stderr)
                    return 1
                report["decoded"][channel.topic] += 1
                if schema.name == "foxglove.SceneUpdate":
                    report["scene_entities"][channel.topic] += len(decoded.entities)
                    for e in decoded.entities:
                        if not e.frame_id or not e.id:
                            print(f"{channel.topic}: entity without frame or id", file=sys.stderr)
                            return 1
                elif schema.name == "foxglove.FrameTransforms":
                    report["transforms"] += len(decoded.transforms)
                    for t in decoded.transforms:
                        if t.parent_frame_id != "world" or not t.child_frame_id:
                            print(f"{channel.topic}: bad transform {t}", file=sys.stderr)
                            return 1
        for m in reader.iter_metadata():
            report["metadata"].append(m.name)
        for a in reader.iter_attachments():
            report["attachments"].append({"name": a.name, "media_type": a.media_type, "bytes": len(a.data)})
    print(json.dumps(report, sort_keys=True))
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    sys.exit(main(sys.argv[1]))
