"""The serial link to the firmware: docs/protocol.md, companion side.

Layers, bottom up (each pure except where noted):

- ``crc``, ``cobs``: CRC-16/CCITT-FALSE and COBS.
- ``codes``: message types, error/event codes, flag bits, configuration keys (§3, §5, §7).
- ``protocol``: message bodies as frozen dataclasses, in firmware units.
- ``framing``: packets, wire frames and the streaming FrameDecoder (§1-2).
- ``errors``: the human text of NAKs; CommandRejected.
- ``units``, ``firmware_settings``, ``status``: the only conversions between SI and
  firmware units.
- ``transport`` (I/O): the Transport protocol, SerialTransport, an in-memory pair.
- ``channel``: seq numbers, retransmissions, reply matching, heartbeats (§4-5).
- ``robot``: the typed Robot API a session uses.
"""
