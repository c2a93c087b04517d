"""Decode a physhsi recording with the official Python `mcap` readers and print a JSON summary.

Used by the ignored test `python_mcap_decodes_the_recording` (tests/python.rs):
    python3 python_check.py file.mcap
prints {"library": ..., "topics": {topic: {"schema": ..., "count": n, "first": {...}}}, "metadata": {...}}
"""

import json
import sys

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
from google.protobuf.json_format import MessageToDict


def main(path):
    out = {"topics": {}, "metadata": {}}
    factory = DecoderFactory()
    decoders = {}
    with open(path, "rb") as f:
        reader = make_reader(f)
        out["library"] = reader.get_header().library
        for record in reader.iter_metadata():
            out["metadata"][record.name] = dict(record.metadata)
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            if channel.message_encoding == "json":
                value = json.loads(message.data)
            else:
                if channel.id not in decoders:
                    decoders[channel.id] = factory.decoder_for(channel.message_encoding, schema)
                decoded = decoders[channel.id](message.data)
                value = MessageToDict(decoded, preserving_proto_field_name=True)
            entry = out["topics"].setdefault(
                channel.topic, {"schema": schema.name, "count": 0, "first": value}
            )
            entry["count"] += 1
    print(json.dumps(out))


if __name__ == "__main__":
    main(sys.argv[1])
