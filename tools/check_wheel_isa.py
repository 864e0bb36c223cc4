#!/usr/bin/env python3
"""The extension runs on any x86-64 CPU: no instruction beyond baseline x86-64
(SSE2) outside the kernels chosen at run time.

    python3 tools/check_wheel_isa.py UNSTRIPPED.so [--stripped SHIPPED.so]

Disassembles UNSTRIPPED.so (`objdump -d`, demangled), groups its instructions
by function, and finds every instruction that needs more than baseline
x86-64: VEX/EVEX-encoded ones (AVX, AVX2, FMA, AVX-512: `v...` mnemonics,
ymm/zmm/k registers), SSE3 to SSE4.2, BMI1/2, POPCNT, LZCNT, MOVBE, AES and
the like. Each function holding one must be a kernel that the code reaches
only after checking the CPU at run time (DISPATCHED below: lunarlab-nn's
AVX2 and AVX-512 kernels, and those of matrixmultiply, memchr, crc32fast,
crc32c, sha2, simd-adler32 and ab_glyph_rasterizer); any other fails
the check, naming it. Each crate there checks the CPU itself
(is_x86_feature_detected! or cpufeatures) before calling its kernel.

The wheel's own library is stripped, so its functions have no names:
--stripped checks that its code (.text, .rodata) is byte for byte that of
UNSTRIPPED.so, the same build linked with symbols, so the verdict is the
shipped binary's.
"""

from __future__ import annotations

import argparse
import hashlib
import re
import subprocess
import sys
from collections import Counter, defaultdict
from pathlib import Path

# Beyond SSE2 without a VEX prefix (SSE3, SSSE3, SSE4.1, SSE4.2, POPCNT,
# LZCNT, BMI1/2, MOVBE, ADX, AES, CLMUL, SHA, F16C, RDRAND...).
BEYOND_BASELINE = {
    # SSE3
    "addsubps", "addsubpd", "haddps", "haddpd", "hsubps", "hsubpd", "lddqu", "movddup",
    "movshdup", "movsldup", "fisttp",
    # SSSE3
    "pabsb", "pabsw", "pabsd", "palignr", "phaddw", "phaddd", "phaddsw", "phsubw", "phsubd",
    "phsubsw", "pmaddubsw", "pmulhrsw", "pshufb", "psignb", "psignw", "psignd",
    # SSE4.1
    "blendps", "blendpd", "blendvps", "blendvpd", "dpps", "dppd", "extractps", "insertps",
    "movntdqa", "mpsadbw", "packusdw", "pblendvb", "pblendw", "pcmpeqq", "pextrb", "pextrd",
    "pextrq", "phminposuw", "pinsrb", "pinsrd", "pinsrq", "pmaxsb", "pmaxsd", "pmaxud",
    "pmaxuw", "pminsb", "pminsd", "pminud", "pminuw", "pmovsxbw", "pmovsxbd", "pmovsxbq",
    "pmovsxwd", "pmovsxwq", "pmovsxdq", "pmovzxbw", "pmovzxbd", "pmovzxbq", "pmovzxwd",
    "pmovzxwq", "pmovzxdq", "pmuldq", "pmulld", "ptest", "roundps", "roundpd", "roundss",
    "roundsd",
    # SSE4.2, POPCNT, LZCNT
    "pcmpestri", "pcmpestrm", "pcmpistri", "pcmpistrm", "pcmpgtq", "crc32", "popcnt", "lzcnt",
    # BMI1/2, ADX, MOVBE (VEX-encoded BMI has no `v` prefix)
    "andn", "bextr", "blsi", "blsmsk", "blsr", "bzhi", "mulx", "pdep", "pext", "rorx", "sarx",
    "shlx", "shrx", "adcx", "adox", "movbe",
    # AES, CLMUL, SHA, RDRAND, RDSEED
    "aesenc", "aesenclast", "aesdec", "aesdeclast", "aesimc", "aeskeygenassist", "pclmulqdq",
    "sha1rnds4", "sha1nexte", "sha1msg1", "sha1msg2", "sha256rnds2", "sha256msg1",
    "sha256msg2", "rdrand", "rdseed",
}
# `v` mnemonics that are not AVX.
NOT_VEX = {"verr", "verw", "vmcall", "vmlaunch", "vmresume", "vmxoff", "vmxon", "vmread",
           "vmwrite", "vmptrld", "vmptrst", "vmclear", "vmfunc"}
# `tzcnt` is `rep bsf`: LLVM emits it for baseline x86-64 where the two agree
# (a non-zero operand), and a CPU without BMI1 runs it as `bsf`.
WIDE_REGISTER = re.compile(r"%(ymm|zmm)\d+|%k[0-7]\b")

# The functions that may hold such instructions: each is reached only after a
# run-time check of the CPU (is_x86_feature_detected! or cpuid), as
# #[target_feature(enable = ...)] functions.
DISPATCHED = (
    re.compile(r"^lunarlab_nn::gemm::avx(2|512)::"),       # the MLP's GEMM kernels
    re.compile(r"^lunarlab_nn::(optim|peak|kernels|mlp)::.*(avx|fma)", re.IGNORECASE),
    re.compile(r"^matrixmultiply::"),                      # its AVX/FMA sgemm kernels, packing
    re.compile(r"^memchr::arch::x86_64::"),                # memchr's AVX2 searchers
    re.compile(r"^ab_glyph_rasterizer::raster::draw_line_(avx2|sse4_2)"),  # plot text
    re.compile(r"^crc32c::hw_x86_64::"),                   # TensorBoard's CRC32C (SSE4.2)
    re.compile(r"^crc32fast::specialized::pclmulqdq::"),   # PNG/gzip CRC32 (PCLMUL)
    re.compile(r"^sha2::sha256::x86::"),                   # SHA-NI, through cpufeatures
    re.compile(r"^simd_adler32::imp::(avx2|ssse3|avx512|sse2)::"),  # PNG's Adler-32
    re.compile(r"^std_detect::"),                          # cpuid itself (xgetbv)
)

FUNCTION = re.compile(r"^[0-9a-f]+ <(.+)>:$")
INSTRUCTION = re.compile(r"^\s*[0-9a-f]+:\s+(\S+)\s*(.*)$")
PREFIXES = {"lock", "rep", "repz", "repnz", "repe", "repne", "data16", "cs", "ds", "notrack",
            "bnd"}


def needs_more_than_baseline(mnemonic: str, operands: str) -> bool:
    """Whether one instruction needs more than baseline x86-64 (SSE2)."""
    base = mnemonic.split(".")[0]  # vmovups.s and the like
    if base in NOT_VEX:
        return False
    if base.startswith("v"):
        return True
    if WIDE_REGISTER.search(operands):
        return True
    # popcntq, lzcntl, crc32b, ...: objdump adds an operand-size suffix.
    return base in BEYOND_BASELINE or base.rstrip("bwlq") in BEYOND_BASELINE


def beyond_baseline(library: Path) -> dict[str, Counter[str]]:
    """Per function, the count of each instruction beyond baseline x86-64."""
    objdump = subprocess.run(
        ["objdump", "-d", "-C", "--no-show-raw-insn", "-M", "suffix", str(library)],
        check=True, capture_output=True, text=True,
    ).stdout
    found: dict[str, Counter[str]] = defaultdict(Counter)
    function = "?"
    for line in objdump.splitlines():
        head = FUNCTION.match(line)
        if head:
            function = head.group(1)
            continue
        instruction = INSTRUCTION.match(line)
        if not instruction:
            continue
        words = (instruction.group(1) + " " + instruction.group(2)).split()
        while words and words[0] in PREFIXES:
            words = words[1:]
        if not words:
            continue
        mnemonic, operands = words[0], " ".join(words[1:])
        if needs_more_than_baseline(mnemonic, operands):
            found[function][mnemonic] += 1
    return found


def section_digest(library: Path, section: str) -> str:
    """The SHA-256 of one section's bytes (readelf's offset and size)."""
    headers = subprocess.run(["readelf", "-W", "-S", str(library)], check=True,
                             capture_output=True, text=True).stdout
    for line in headers.splitlines():
        fields = line.replace("[ ", "[").split()
        if len(fields) > 5 and fields[1] == section:
            offset, size = int(fields[4], 16), int(fields[5], 16)
            with library.open("rb") as f:
                f.seek(offset)
                return hashlib.sha256(f.read(size)).hexdigest()
    sys.exit(f"check_wheel_isa: {library} has no {section} section")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("library", type=Path, help="the extension built with its symbols")
    parser.add_argument("--stripped", type=Path, help="the shipped (stripped) extension")
    args = parser.parse_args()

    if args.stripped is not None:
        for section in (".text", ".rodata"):
            if section_digest(args.library, section) != section_digest(args.stripped, section):
                sys.exit(f"check_wheel_isa: {section} of {args.stripped} differs from "
                         f"{args.library}'s: they are not the same build")
        print(f"check_wheel_isa: {args.stripped.name} has the same .text and .rodata as "
              f"{args.library}")

    found = beyond_baseline(args.library)
    allowed = {name: c for name, c in found.items() if any(p.search(name) for p in DISPATCHED)}
    stray = {name: c for name, c in found.items() if name not in allowed}
    total = sum(sum(c.values()) for c in allowed.values())
    print(f"check_wheel_isa: {total} instructions beyond baseline x86-64 in "
          f"{len(allowed)} run-time dispatched functions")
    by_owner: Counter[str] = Counter()
    for name, counts in allowed.items():
        by_owner["::".join(name.split("::")[:3])] += sum(counts.values())
    for owner, count in by_owner.most_common():
        print(f"  {count:7d}  {owner}")
    if stray:
        print(f"check_wheel_isa: {len(stray)} functions outside the dispatched kernels need "
              "more than baseline x86-64:", file=sys.stderr)
        for name, counts in sorted(stray.items()):
            print(f"  {name}: {dict(counts)}", file=sys.stderr)
        return 1
    print("check_wheel_isa: no instruction beyond baseline x86-64 outside them")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
