"""A JSON decoder for mcap's own readers (mcap ships none), for tools reading the archive.

Example::

    from mcap.reader import make_reader
    from gripwatch.archive import JsonDecoderFactory

    with open("recordings/gripwatch-20260504T130211Z-4242.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[JsonDecoderFactory()])
        for _schema, _channel, _message, plan in reader.iter_decoded_messages(
                topics=["/gripwatch/plans"], log_time_order=False):
            print(plan["name"], plan["revision"], len(plan["result"]["grips"]))

``log_time_order=False`` keeps the file order. A file whose writer was killed has no
summary, which the seeking reader needs: read it with ``read_archive`` (or mcap's
``StreamReader``), which return every complete chunk.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any

from mcap.decoder import DecoderFactory
from mcap.records import Schema

__all__ = ["JsonDecoderFactory"]


class JsonDecoderFactory(DecoderFactory):
    """Decodes channels whose message encoding is ``json`` (any schema) into Python values."""

    def decoder_for(
        self, message_encoding: str, schema: Schema | None
    ) -> Callable[[bytes], Any] | None:
        if message_encoding != "json":
            return None
        return json.loads
