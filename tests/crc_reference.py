"""A reference CRC-16 for the tests, written from the Protocol 2.0 description (polynomial
0x8005, start 0, no reflection) bit by bit, independent of the SDK and of biped.protocol."""


def crc16(data: bytes) -> int:
    crc = 0
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x8005) if crc & 0x8000 else (crc << 1)
            crc &= 0xFFFF
    return crc
