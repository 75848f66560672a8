"""The emulated bus's packet engine."""

from biped.emulator.engine.chain import Chunk, EmulatedChain

__all__ = ["Chunk", "EmulatedChain"]
