"""A universal ("fat") Mach-O from thin ones: what lipo -create writes, for the darwin64 binary that
carries x86_64 and arm64 in one file (no lipo is at hand where the FMUs are built).

The fat header and its table are big-endian: magic 0xCAFEBABE, the number of slices, then for each
its CPU type and subtype (as its own header says them, without the capability bits), offset, size and
alignment (a power of two: 2^12 for x86_64, 2^14 for arm64, lipo's choices, so pages map as they are).
"""
from __future__ import annotations

import struct

FAT_MAGIC = 0xCAFEBABE
THIN_MAGIC = 0xFEEDFACF                     # a 64-bit Mach-O, little-endian
CPU_ARM64, CPU_X86_64 = 0x0100000C, 0x01000007
ALIGN = {CPU_X86_64: 12, CPU_ARM64: 14}
CAPABILITY_BITS = 0xFF000000


def thin_cpu(data: bytes) -> tuple[int, int]:
    """(CPU type, subtype without capability bits) of a thin 64-bit Mach-O; ValueError if it is not one."""
    if len(data) < 32 or struct.unpack_from("<I", data)[0] != THIN_MAGIC:
        raise ValueError("not a 64-bit little-endian Mach-O")
    cputype, subtype = struct.unpack_from("<iI", data, 4)
    return cputype, subtype & ~CAPABILITY_BITS


def fat(slices: list[bytes]) -> bytes:
    """The universal Mach-O of these thin ones, in their order."""
    header = struct.pack(">II", FAT_MAGIC, len(slices))
    table, body, at = b"", b"", 8 + 20 * len(slices)
    for data in slices:
        cputype, subtype = thin_cpu(data)
        align = ALIGN.get(cputype, 14)
        start = -(-at // (1 << align)) * (1 << align)
        body += b"\0" * (start - at) + data
        table += struct.pack(">iIIII", cputype, subtype, start, len(data), align)
        at = start + len(data)
    return header + table + body
