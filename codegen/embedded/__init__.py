"""Embedded build of the generated controller: Cortex-M4F cross compilation, a bare-metal
firmware for QEMU's mps2-an386 board (start-up code, linker script, closed-loop program),
and what is measured on them (flash, RAM, instructions per step).

The C and linker sources live next to this file; :data:`SOURCE_DIR` locates them.
"""

from __future__ import annotations

from pathlib import Path

#: Directory holding startup.c, the linker script and the firmware's C sources.
SOURCE_DIR = Path(__file__).resolve().parent

#: The linker script for QEMU's mps2-an386 (Cortex-M4) board.
LINKER_SCRIPT = SOURCE_DIR / "mps2_an386.ld"
