"""Dynamixel wire protocol (packets of Protocol 1.0 and 2.0), shared by the bus and the emulator."""

from biped.protocol.packets import BROADCAST_ID, Instruction, StatusPacket, build_instruction, parse_status

__all__ = ["BROADCAST_ID", "Instruction", "StatusPacket", "build_instruction", "parse_status"]
