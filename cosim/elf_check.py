"""Check an FMU's shared object before the dynamic loader sees it.

``dlopen`` maps the file's segments and trusts its headers: a truncated file
whose segments point past the end of the file dies with SIGBUS inside the
load, and a library built for another machine fails with a message that names
no FMU.  :func:`check_shared_object` reads the ELF header, the program and
section headers and the dynamic symbol table with bounds-checked reads only
and returns a list of problems (empty: the file is fit to load), so a corrupt
file is refused with its name and the reason before it is loaded.

This guards against damaged and foreign files (truncation, bit rot, a binary
for the wrong platform, a library without the FMI functions), not against a
crafted one: loading a shared library runs its code, whatever its headers say.
"""

from __future__ import annotations

import platform
import struct
import sys
from dataclasses import dataclass

#: The FMI 2.0 functions every co-simulation FMU exports (fmi2Functions.h: the
#: common functions and the co-simulation ones), all of which fmpy's FMU2Slave binds.
FMI2_CS_FUNCTIONS = (
    "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate",
    "fmi2FreeInstance", "fmi2SetupExperiment", "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset",
    "fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString",
    "fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean", "fmi2SetString",
    "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate", "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate", "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives", "fmi2DoStep", "fmi2CancelStep",
    "fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus", "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
)

#: e_machine values by ``platform.machine()``.
MACHINES = {"x86_64": (62, "x86-64"), "amd64": (62, "x86-64"), "aarch64": (183, "AArch64"),
            "arm64": (183, "AArch64"), "ppc64le": (21, "PowerPC64"), "s390x": (22, "S/390"),
            "riscv64": (243, "RISC-V")}
MACHINE_NAMES = {3: "x86 (32-bit)", 40: "ARM (32-bit)", 62: "x86-64", 183: "AArch64",
                 21: "PowerPC64", 22: "S/390", 243: "RISC-V"}

PT_LOAD, PT_DYNAMIC = 1, 2
SEGMENT_NAMES = {PT_LOAD: "loadable segment", PT_DYNAMIC: "dynamic segment"}
SHT_NOBITS, SHT_DYNSYM = 8, 11
DT_NULL, DT_NEEDED, DT_HASH, DT_STRTAB, DT_SYMTAB, DT_STRSZ, DT_SYMENT = 0, 1, 4, 5, 6, 10, 11
DT_GNU_HASH = 0x6FFFFEF5
STT_FUNC, STB_GLOBAL, STB_WEAK = 2, 1, 2
SYM_SIZE, DYN_SIZE, PHDR_SIZE, SHDR_SIZE, EHDR_SIZE = 24, 16, 56, 64, 64
MAX_SYMBOLS = 1 << 20


class ElfProblem(Exception):
    """One reason the file cannot be loaded (internal: check_shared_object returns the text)."""


@dataclass(frozen=True)
class Host:
    """What this process can load: ELF class (64-bit), byte order and machine."""

    elf_class: int          # 1: 32-bit, 2: 64-bit
    little_endian: bool
    machine: int
    machine_name: str


def host() -> Host:
    machine = platform.machine().lower()
    if machine not in MACHINES:
        raise ElfProblem(f"this host's architecture {machine!r} is not one vsensor knows")
    code, name = MACHINES[machine]
    return Host(2 if sys.maxsize > 2**32 else 1, sys.byteorder == "little", code, name)


class _Reader:
    """Bounds-checked little/big-endian reads from bytes; a read past the end raises ElfProblem."""

    def __init__(self, data: bytes, little: bool) -> None:
        self.data, self.order = data, "<" if little else ">"

    def unpack(self, fmt: str, offset: int, what: str) -> tuple[int, ...]:
        size = struct.calcsize(self.order + fmt)
        if offset < 0 or offset + size > len(self.data):
            raise ElfProblem(f"{what} at byte {offset} lies past the end of the file "
                             f"({len(self.data)} bytes): the file is truncated or corrupt")
        return struct.unpack_from(self.order + fmt, self.data, offset)

    def span(self, offset: int, size: int, what: str) -> None:
        if offset < 0 or size < 0 or offset + size > len(self.data):
            raise ElfProblem(f"{what} (bytes {offset} to {offset + size}) lies past the end of the file "
                             f"({len(self.data)} bytes): the file is truncated or corrupt")

    def cstring(self, offset: int, limit: int, what: str) -> str:
        end = self.data.find(b"\0", offset, limit)
        if offset < 0 or offset >= limit or end < 0:
            raise ElfProblem(f"{what} at byte {offset} is not a terminated string inside its table")
        return self.data[offset:end].decode("latin-1")


@dataclass(frozen=True)
class _Segment:
    kind: int
    offset: int
    vaddr: int
    filesz: int
    memsz: int


def _header(data: bytes, want: Host) -> tuple[_Reader, int, int, int, int, int, int]:
    if not data:
        raise ElfProblem("the file is empty (0 bytes)")
    if len(data) < 16 or data[:4] != b"\x7fELF":
        raise ElfProblem(f"not an ELF shared object ({len(data)} bytes, no ELF magic number)")
    elf_class, byte_order = data[4], data[5]
    if elf_class != want.elf_class:
        bits = {1: "32-bit", 2: "64-bit"}
        raise ElfProblem(f"it is a {bits.get(elf_class, f'class {elf_class}')} ELF file; this host loads "
                         f"{bits[want.elf_class]} ELF ({want.machine_name})")
    if byte_order not in (1, 2) or (byte_order == 1) != want.little_endian:
        orders = {1: "little-endian", 2: "big-endian"}
        raise ElfProblem(f"its byte order ({orders.get(byte_order, f'code {byte_order}')}) is not this "
                         f"host's ({orders[1 if want.little_endian else 2]})")
    if len(data) < EHDR_SIZE:
        raise ElfProblem(f"the ELF header is truncated ({len(data)} of {EHDR_SIZE} bytes)")
    r = _Reader(data, want.little_endian)
    e_type, machine = r.unpack("HH", 16, "the ELF header")
    if machine != want.machine:
        raise ElfProblem(f"it is built for {MACHINE_NAMES.get(machine, f'machine {machine}')}, "
                         f"this host is {want.machine_name}")
    if e_type != 3:
        raise ElfProblem(f"it is not a shared object (ELF type {e_type}, a shared object is 3)")
    phoff, shoff = r.unpack("QQ", 32, "the ELF header")
    phentsize, phnum, shentsize, shnum = r.unpack("HHHH", 54, "the ELF header")
    return r, phoff, phentsize, phnum, shoff, shentsize, shnum


def _segments(r: _Reader, phoff: int, phentsize: int, phnum: int) -> list[_Segment]:
    if phnum == 0 or phentsize != PHDR_SIZE:
        raise ElfProblem(f"its program header table is invalid ({phnum} entries of {phentsize} bytes)")
    r.span(phoff, phnum * PHDR_SIZE, "the program header table")
    segs = []
    for i in range(phnum):
        kind, _flags, offset, vaddr, _paddr, filesz, memsz, _align = r.unpack(
            "IIQQQQQQ", phoff + i * PHDR_SIZE, "a program header")
        seg = _Segment(kind, offset, vaddr, filesz, memsz)
        if filesz:
            r.span(offset, filesz, f"{SEGMENT_NAMES.get(kind, 'segment')} {i}")
        if kind == PT_LOAD and filesz > memsz:
            raise ElfProblem(f"loadable segment {i} holds more bytes in the file ({filesz}) than in memory ({memsz})")
        segs.append(seg)
    if not any(s.kind == PT_LOAD for s in segs):
        raise ElfProblem("it has no loadable segment")
    return segs


def _sections(r: _Reader, shoff: int, shentsize: int, shnum: int) -> None:
    """The section headers are not needed to load, but they end the file: a file cut short loses them."""
    if shoff == 0 and shnum == 0:
        return
    if shentsize != SHDR_SIZE:
        raise ElfProblem(f"its section header entries are {shentsize} bytes, not {SHDR_SIZE}")
    r.span(shoff, shnum * SHDR_SIZE, "the section header table")
    for i in range(shnum):
        _name, kind, _flags, _addr, offset, size = r.unpack("IIQQQQ", shoff + i * SHDR_SIZE,
                                                            "a section header")
        if kind != SHT_NOBITS and size:
            r.span(offset, size, f"section {i}")


def _file_offset(segs: list[_Segment], vaddr: int, size: int, what: str) -> int:
    """The file offset of [vaddr, vaddr + size) inside one loadable segment's file bytes."""
    for s in segs:
        if s.kind == PT_LOAD and s.vaddr <= vaddr and vaddr + size <= s.vaddr + s.filesz:
            return s.offset + (vaddr - s.vaddr)
    raise ElfProblem(f"{what} (address {vaddr:#x}, {size} bytes) is not inside the file's loaded bytes")


def _dynamic(r: _Reader, segs: list[_Segment]) -> dict[int, list[int]]:
    dyn = [s for s in segs if s.kind == PT_DYNAMIC]
    if len(dyn) != 1:
        raise ElfProblem(f"it has {len(dyn)} dynamic segments, a shared object has one")
    entries: dict[int, list[int]] = {}
    seg = dyn[0]
    for off in range(seg.offset, seg.offset + seg.filesz - DYN_SIZE + 1, DYN_SIZE):
        tag, value = r.unpack("qQ", off, "a dynamic entry")
        if tag == DT_NULL:
            return entries
        entries.setdefault(tag, []).append(value)
    raise ElfProblem("its dynamic section has no terminating entry")


def _symbol_count(r: _Reader, segs: list[_Segment], dyn: dict[int, list[int]]) -> int:
    if DT_HASH in dyn:
        off = _file_offset(segs, dyn[DT_HASH][0], 8, "the symbol hash table")
        return r.unpack("II", off, "the symbol hash table")[1]
    if DT_GNU_HASH not in dyn:
        raise ElfProblem("it has no symbol hash table (DT_HASH or DT_GNU_HASH): no symbol can be found")
    vaddr = dyn[DT_GNU_HASH][0]
    off = _file_offset(segs, vaddr, 16, "the GNU symbol hash table")
    nbuckets, symoffset, bloom_size, _shift = r.unpack("IIII", off, "the GNU symbol hash table")
    if nbuckets > MAX_SYMBOLS or bloom_size > MAX_SYMBOLS:
        raise ElfProblem(f"its GNU hash table claims {nbuckets} buckets and {bloom_size} bloom words")
    head = 16 + 8 * bloom_size + 4 * nbuckets        # header, bloom filter, buckets; then the chains
    _file_offset(segs, vaddr, head, "the GNU symbol hash table")
    last = max(r.unpack(f"{nbuckets}I", off + head - 4 * nbuckets, "the GNU hash buckets"), default=0)
    if last < symoffset:
        return symoffset
    while last < MAX_SYMBOLS:
        at = head + 4 * (last - symoffset)
        _file_offset(segs, vaddr + at, 4, "the GNU hash chains")
        (value,) = r.unpack("I", off + at, "the GNU hash chains")
        if value & 1:
            return last + 1
        last += 1
    raise ElfProblem(f"its GNU hash chains run past {MAX_SYMBOLS} symbols")


def _exported_functions(r: _Reader, segs: list[_Segment]) -> set[str]:
    dyn = _dynamic(r, segs)
    for tag, name in ((DT_STRTAB, "DT_STRTAB"), (DT_SYMTAB, "DT_SYMTAB"), (DT_STRSZ, "DT_STRSZ")):
        if tag not in dyn:
            raise ElfProblem(f"its dynamic section has no {name}: it exports no symbols")
    if dyn.get(DT_SYMENT, [SYM_SIZE])[0] != SYM_SIZE:
        raise ElfProblem(f"its symbols are {dyn[DT_SYMENT][0]} bytes each, not {SYM_SIZE}")
    strsz = dyn[DT_STRSZ][0]
    strtab = _file_offset(segs, dyn[DT_STRTAB][0], strsz, "the dynamic string table")
    for needed in dyn.get(DT_NEEDED, []):
        r.cstring(strtab + needed, strtab + strsz, "the name of a needed library")
    count = _symbol_count(r, segs, dyn)
    if count > MAX_SYMBOLS:
        raise ElfProblem(f"its hash table claims {count} symbols")
    symtab = _file_offset(segs, dyn[DT_SYMTAB][0], count * SYM_SIZE, "the dynamic symbol table")
    names = set()
    for i in range(count):
        st_name, info, _other, shndx, _value, _size = r.unpack("IBBHQQ", symtab + i * SYM_SIZE, "a symbol")
        if shndx != 0 and info & 0xF == STT_FUNC and info >> 4 in (STB_GLOBAL, STB_WEAK):
            names.add(r.cstring(strtab + st_name, strtab + strsz, f"the name of symbol {i}"))
    return names


def exported_functions(data: bytes, want: Host | None = None) -> set[str]:
    """The functions the shared object exports (its dynamic symbol table); raises ElfProblem."""
    r, phoff, phentsize, phnum, *_ = _header(data, want or host())
    return _exported_functions(r, _segments(r, phoff, phentsize, phnum))


def check_shared_object(data: bytes, required: tuple[str, ...] = FMI2_CS_FUNCTIONS,
                        want: Host | None = None) -> list[str]:
    """Problems that would stop (or crash) loading this shared object here; [] when it is fit.

    data: the file's bytes.  required: function names it must export.  want: the host to load on
    (default: this one)."""
    try:
        target = want or host()
        r, phoff, phentsize, phnum, shoff, shentsize, shnum = _header(data, target)
        segs = _segments(r, phoff, phentsize, phnum)
        _sections(r, shoff, shentsize, shnum)
        exported = _exported_functions(r, segs)
    except ElfProblem as exc:
        return [str(exc)]
    missing = [n for n in required if n not in exported]
    if missing:
        return [f"it does not export {', '.join(missing)} (FMI 2.0 co-simulation functions)"]
    return []
