"""Writes the stub macOS SDK of the darwin64 cross build: DIR/usr/lib/libSystem.tbd (with
libc.tbd and libm.tbd as copies of it, as in Apple's SDK), from the libSystem.tbd text stub that
the `ziglang` wheel ships, with every `arm64e-*` target renamed `arm64-*` and every
`arm64e.x1-*` target dropped: lld 14 (ld64.lld-14) reads neither, and the arm64 slice of the
FMU's dylib links against the same symbols.

    python scripts/macos_sdk_stub.py DIR      (with the venv of scripts/platforms-requirements.txt)
"""

from __future__ import annotations

import re
import sys
from pathlib import Path


def fix_targets(text: str) -> str:
    """Every `targets: [ ... ]` list with arm64e renamed arm64 and arm64e.x1 dropped."""

    def one(m: re.Match) -> str:
        out: list[str] = []
        for item in (s.strip() for s in m.group(2).split(",")):
            if not item or item.startswith("arm64e."):
                continue
            if item.startswith("arm64e-"):
                item = "arm64-" + item[len("arm64e-") :]
            if item not in out:
                out.append(item)
        return f"{m.group(1)}[ {', '.join(out)} ]"

    return re.sub(r"(targets:\s*)\[([^\]]*)\]", one, text)


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    import ziglang

    source = Path(ziglang.__file__).parent / "lib" / "libc" / "darwin" / "libSystem.tbd"
    text = fix_targets(source.read_text())
    if "arm64e" in text or "arm64-macos" not in text or "x86_64-macos" not in text:
        print(f"{source}: unexpected targets after the rewrite", file=sys.stderr)
        return 1
    lib = Path(sys.argv[1]) / "usr" / "lib"
    lib.mkdir(parents=True, exist_ok=True)
    for name in ("libSystem.tbd", "libc.tbd", "libm.tbd"):
        path = lib / name
        if not path.is_file() or path.read_text() != text:
            path.write_text(text)
    print(f"wrote {lib}/libSystem.tbd, libc.tbd, libm.tbd from {source}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
