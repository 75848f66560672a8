"""Dynamixel wire protocol (packets of Protocol 1.0 and 2.0, their error codes and CRC),
shared by the bus's scanner and the emulator."""

from biped.protocol.packets import (
    BROADCAST_ID,
    MAX_ID,
    Error1,
    Error2,
    Instruction,
    PacketParser,
    StatusPacket,
    build_instruction,
    crc16,
    parse_status,
)

__all__ = ["BROADCAST_ID", "MAX_ID", "Error1", "Error2", "Instruction", "PacketParser",
           "StatusPacket", "build_instruction", "crc16", "parse_status"]
