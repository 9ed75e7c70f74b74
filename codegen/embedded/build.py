"""``annsym build``: the generated controller compiled into a library, a program around it,
and the measured flash and RAM of the controller.

Output directory layout::

    DIR/libannsym.a     the controller alone (generated C of codegen.generator)
    DIR/include/        the headers that go with that library
    DIR/firmware.elf    embedded targets: bare-metal closed loop for QEMU (mps2-an386 for
                        cortex-m4, mps2-an500 for cortex-m7, virt for riscv32)
    DIR/closed_loop     host: the same closed-loop program built for the host
    DIR/size.json       flash and RAM of the controller (see :func:`measure`)
    DIR/src/, DIR/obj/  generated sources and objects (kept for inspection)

The program is the closed loop of the scenario (``closed_loop_main.c``; the paper's Section 5
by default): controller and plant, printing its log over semihosting (firmware) or to stdout
(host); :mod:`codegen.qemu` runs it. Compiled artefacts are deterministic functions of their
inputs; :func:`build_cached` keeps them under ``$ANNSYM_CACHE/embedded`` keyed by a hash of every input.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import subprocess
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from annsym import strict_json
from codegen import outdir
from codegen.compile import compiler_failure
from codegen.embedded import LINKER_SCRIPT, SOURCE_DIR
from codegen.embedded.plant import PlantSources, generate_plant
from codegen.embedded.targets import TARGETS as EMBEDDED_TARGETS
from codegen.embedded.toolchain import (
    OWN_WARNINGS,
    CallGraph,
    Toolchain,
    ToolchainError,
    program_stack_depths,
    run,
    section_sizes,
    symbol_sizes,
    toolchain,
    undefined_symbols,
)

PRECISIONS = ("float", "double")
VARIANTS = ("speed", "size")

#: The controller's entry point: the root of the stack-depth analysis.
STEP_FUNCTION = "annsym_step"

#: Types whose size is the RAM a user of the library allocates for it.
RAM_TYPES = {"state_bytes": "annsym_state", "params_bytes": "annsym_params"}

#: Program sources of this package, by target (closed_loop_main.c is shared).
PROGRAM_SOURCES = {
    "host": ("platform_host.c", "closed_loop_main.c"),
    **{name: (*t.sources, "closed_loop_main.c") for name, t in EMBEDDED_TARGETS.items()},
}
PROGRAM_NAMES = {"host": "closed_loop", **{name: "firmware.elf" for name in EMBEDDED_TARGETS}}

#: Warnings for generated code: reported, not fatal (they are the generator's to fix).
GENERATED_WARNINGS = ("-Wall", "-Wextra", "-Wdouble-promotion", "-Wfloat-conversion")


@dataclass(frozen=True)
class ControllerSources:
    """The generated controller: C sources of the library and the public headers."""

    sources: tuple[Path, ...]
    headers: tuple[Path, ...]
    include_dirs: tuple[Path, ...]
    manifest: dict = field(default_factory=dict, compare=False)


@dataclass(frozen=True)
class BuildResult:
    """Paths of one build and its ``size.json`` content."""

    out_dir: Path
    target: str
    precision: str
    variant: str
    library: Path
    include_dir: Path
    program: Path
    size: dict

    @property
    def size_json(self) -> Path:
        return self.out_dir / "size.json"


def generate_controller(src_dir: Path, precision: str, variant: str, scenario: Any = None) -> ControllerSources:
    """The controller C of ``codegen.generator`` for ``precision``, ``variant`` and ``scenario``
    (None: the paper's)."""
    try:
        from codegen.generator import generate
    except ImportError as exc:  # the generator is another module's; say clearly what is missing
        raise ToolchainError(f"codegen.generator is not available: {exc}") from exc
    manifest = generate(src_dir, precision, variant, scenario=scenario)
    return controller_sources_from_manifest(src_dir, manifest)


def controller_sources_from_manifest(src_dir: Path, manifest: dict) -> ControllerSources:
    """Library sources (``.c``) and headers (``.h``) of the build the manifest describes
    (``manifest["build"]["files"]``, as :func:`codegen.generator.generate` writes it)."""
    names = manifest.get("build", {}).get("files", [])
    sources = tuple(src_dir / n for n in names if n.endswith(".c"))
    headers = tuple(src_dir / n for n in names if n.endswith(".h"))
    if not sources or not any(h.name == "annsym.h" for h in headers):
        raise ToolchainError(f"the generator's manifest for {src_dir} lists no C sources or no annsym.h: {names}")
    missing = [p.name for p in (*sources, *headers) if not p.is_file()]
    if missing:
        raise ToolchainError(f"the generator did not write {missing} into {src_dir}")
    return ControllerSources(sources, headers, (src_dir,), manifest)


def _copy_controller(controller: ControllerSources, dest: Path) -> ControllerSources:
    """``controller`` copied into ``dest`` (with its manifest), so that a build directory
    holds every source it was compiled from."""
    dest.mkdir(parents=True, exist_ok=True)
    if all(p.parent.resolve() == dest.resolve() for p in (*controller.sources, *controller.headers)):
        return controller

    def copy(paths: tuple[Path, ...]) -> tuple[Path, ...]:
        return tuple(Path(shutil.copy2(p, dest / p.name)) for p in paths)

    if controller.manifest:
        strict_json.write(dest / "manifest.json", controller.manifest)
    return ControllerSources(copy(controller.sources), copy(controller.headers), (dest,), controller.manifest)


def _compile(
    tc: Toolchain, source: Path, obj: Path, flags: Sequence[str], *, log: list[str], callgraph: bool = False
) -> Path:
    source, obj = Path(source).absolute(), Path(obj).absolute()  # the compiler runs in obj's folder
    obj.parent.mkdir(parents=True, exist_ok=True)
    extra = ["-fcallgraph-info=su", "-fstack-usage"] if callgraph else []
    cmd = [tc.cc, *flags, *extra, "-c", str(source), "-o", str(obj)]
    log.append(" ".join(cmd))
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False, cwd=obj.parent)
    except OSError as exc:  # not executable, or not a program at all
        raise ToolchainError(f"{tc.cc} cannot be run: {exc.strerror or exc}") from exc
    if proc.stderr.strip():
        log.append(proc.stderr.rstrip())
    if proc.returncode != 0:
        output = "\n".join((proc.stderr or proc.stdout).splitlines()[-30:])
        raise ToolchainError(compiler_failure(cmd, proc.returncode, output))
    return obj


def compile_library(
    tc: Toolchain, controller: ControllerSources, variant: str, obj_dir: Path, library: Path, log: list[str]
) -> list[Path]:
    """Compile the controller into ``library`` (a static archive); returns the objects."""
    includes = [f"-I{d}" for d in controller.include_dirs]
    flags = [*tc.cflags(variant), *GENERATED_WARNINGS, *includes]
    objs = [
        _compile(tc, src, obj_dir / "lib" / (src.stem + ".o"), flags, log=log, callgraph=True)
        for src in controller.sources
    ]
    library.unlink(missing_ok=True)
    run([tc.ar, "rcs", library, *objs])
    return objs


def compile_program(
    tc: Toolchain,
    variant: str,
    controller_include: Path,
    plant: PlantSources,
    library: Path,
    obj_dir: Path,
    program: Path,
    log: list[str],
) -> Path:
    """The closed-loop program around ``library`` (firmware.elf or the host program)."""
    base = [*tc.cflags(variant), f"-I{controller_include}", f"-I{plant.source.parent}", f"-I{SOURCE_DIR}"]
    if tc.is_embedded:
        base.append(f"-D{EMBEDDED_TARGETS[tc.target].define}")
    # The plant is always optimised for speed: it only makes the emulation faster.
    plant_flags = [*tc.cflags("speed"), *GENERATED_WARNINGS, f"-I{plant.source.parent}"]
    objs = [_compile(tc, plant.source, obj_dir / "prog" / "annsym_fw.o", plant_flags, log=log)]
    for name in PROGRAM_SOURCES[tc.target]:
        objs.append(
            _compile(
                tc, SOURCE_DIR / name, obj_dir / "prog" / (Path(name).stem + ".o"), [*base, *OWN_WARNINGS], log=log
            )
        )
    if tc.is_embedded:
        flags = [f.format(linker_script=LINKER_SCRIPT) for f in EMBEDDED_TARGETS[tc.target].link_flags]
        link = [*tc.arch_flags, *flags, f"-Wl,-Map={program.with_suffix('.map')}"]
    else:
        link = []
    cmd = [tc.cc, *link, *map(str, objs), str(library), "-lm", "-o", str(program)]
    log.append(" ".join(cmd))
    run(cmd)
    return program


def type_sizes(tc: Toolchain, include_dirs: Sequence[Path], obj_dir: Path, types: dict[str, str]) -> dict[str, int]:
    """``sizeof`` of each C type in ``types`` (key -> type name) as the target compiles it: a
    probe object defines one char array per type and ``nm -S`` reads their sizes."""
    probe = obj_dir / "sizeof_probe.c"
    probe.parent.mkdir(parents=True, exist_ok=True)
    body = ['#include "annsym.h"']
    body += [f"char annsym_sizeof_{key}[sizeof({name})];" for key, name in types.items()]
    probe.write_text("\n".join(body) + "\n")
    obj = probe.with_suffix(".o")
    run([tc.cc, *tc.arch_flags, "-std=c99", "-fno-common", *(f"-I{d}" for d in include_dirs), "-c", probe, "-o", obj])
    sizes = symbol_sizes(tc, obj)
    return {key: sizes[f"annsym_sizeof_{key}"] for key in types}


def measure(
    tc: Toolchain, library: Path, objs: Sequence[Path], include_dir: Path, obj_dir: Path, program: Path | None = None
) -> dict:
    """Flash and RAM of the controller library.

    - ``flash_bytes`` = text + data of ``libannsym.a`` (code, constants, initial values);
    - ``ram_bytes`` = static (data + bss of the library) + ``sizeof(annsym_state)`` +
      ``sizeof(annsym_params)`` + the deepest stack below ``annsym_step`` (the work arrays,
      wherever the generated code puts them, are in one of these). The stack depth comes
      from GCC's call graph (``-fcallgraph-info=su``) of the library; the C library's
      functions it calls (``memcpy``, ``memset``, ``expf``, …) are walked in the disassembly
      of the linked ``program`` on the embedded targets
      (:func:`codegen.embedded.toolchain.program_stack_depths`, ``stack_library_frames``);
      on the host, or where that fails, their frames are unknown, counted as 0 and listed
      in ``stack_unknown_frames``. ``stack_library_bytes`` is the depth of ``libannsym.a``
      alone (the C library's frames as 0).
    """
    sizes = section_sizes(tc, library)
    graph = CallGraph.read(sorted(obj.with_suffix(".ci") for obj in objs if obj.with_suffix(".ci").exists()))
    externals: dict[str, int] = {}
    if STEP_FUNCTION in graph.frames:
        own, _, unknown = graph.worst_stack(STEP_FUNCTION)
        if tc.is_embedded and program is not None and unknown:
            externals = program_stack_depths(tc, program, sorted(unknown))
        stack, path, unknown = graph.worst_stack(STEP_FUNCTION, externals)
    else:
        own, stack, path, unknown = 0, 0, [], {STEP_FUNCTION}
    types = type_sizes(tc, [include_dir], obj_dir, RAM_TYPES)
    undefined = sorted(undefined_symbols(tc, library))
    ram = {"static_bytes": sizes.static_ram, **types, "stack_bytes": stack}
    return {
        "library": asdict(sizes),
        "flash_bytes": sizes.flash,
        "ram": ram,
        "ram_bytes": sum(ram.values()),
        "stack_path": [re.sub(r"^.*/", "", fn) for fn in path],  # static functions: "file.c:name"
        "stack_library_bytes": own,
        "stack_library_frames": externals,
        "stack_unknown_frames": sorted(unknown),
        "undefined_symbols": undefined,
    }


def compiler_version(tc: Toolchain) -> str:
    return run([tc.cc, "--version"]).splitlines()[0].strip()


def build(
    out_dir: Path,
    target: str = "cortex-m4",
    precision: str = "float",
    variant: str = "speed",
    *,
    controller: ControllerSources | None = None,
    scenario: Any = None,
    force: bool = False,
) -> BuildResult:
    """Generate (unless ``controller`` is given), compile, link and measure into ``out_dir``;
    the controller and the program's plant are those of ``scenario`` (None: the paper's).

    ``out_dir`` is an output folder (:mod:`codegen.outdir`): new, empty or written by an
    earlier build, else refused unless ``force`` (then the build's files are written into it
    and every other file is left alone). The build runs in a staging folder and its files are
    moved in when it succeeds; an earlier build's files it does not write are removed."""
    _check_choices(precision, variant)
    command = f"annsym build --target {target} --precision {precision} --variant {variant}"
    final = Path(out_dir).absolute()
    with outdir.staged(final, command, force=force) as tmp:
        result = _build_into(tmp, target, precision, variant, controller=controller, scenario=scenario)
        log = tmp / "build.log"
        log.write_text(log.read_text().replace(str(tmp), str(final)))  # the paths the files end up at
    program = final / result.program.relative_to(tmp)
    return BuildResult(
        final, target, precision, variant, final / "libannsym.a", final / "include", program, result.size
    )


def _check_choices(precision: str, variant: str) -> None:
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {PRECISIONS}, got {precision!r}")
    if variant not in VARIANTS:
        raise ValueError(f"variant must be one of {VARIANTS}, got {variant!r}")


def _build_into(
    out_dir: Path,
    target: str,
    precision: str,
    variant: str,
    *,
    controller: ControllerSources | None = None,
    scenario: Any = None,
) -> BuildResult:
    """:func:`build` into the new folder ``out_dir`` (no output-folder rules: a staging folder
    or a cache entry of annsym's own). Every path handed to the compiler is absolute, since it
    runs in the object's folder."""
    _check_choices(precision, variant)
    tc = toolchain(target)
    out_dir = Path(out_dir).absolute()
    out_dir.mkdir(parents=True, exist_ok=True)
    src_dir, obj_dir = out_dir / "src", out_dir / "obj"
    if controller is None:
        controller = generate_controller(src_dir / "controller", precision, variant, scenario)
    else:
        controller = _copy_controller(controller, src_dir / "controller")
    plant = generate_plant(src_dir / "plant", precision, scenario)

    log: list[str] = []
    library = out_dir / "libannsym.a"
    objs = compile_library(tc, controller, variant, obj_dir, library, log)
    include_dir = out_dir / "include"
    include_dir.mkdir(exist_ok=True)
    for header in controller.headers:
        shutil.copy2(header, include_dir / header.name)
    program = compile_program(tc, variant, include_dir, plant, library, obj_dir, out_dir / PROGRAM_NAMES[target], log)

    size = {
        "target": target,
        "precision": precision,
        "variant": variant,
        "compiler": compiler_version(tc),
        "cflags": tc.cflags(variant),
        **measure(tc, library, objs, include_dir, obj_dir, program),
        "program": {"path": program.name, **asdict(section_sizes(tc, program))},
    }
    strict_json.write(out_dir / "size.json", size)
    (out_dir / "build.log").write_text("\n".join(log) + "\n")
    return BuildResult(out_dir, target, precision, variant, library, include_dir, program, size)


# --- cache -------------------------------------------------------------------------------


def cache_root() -> Path:
    """``$ANNSYM_CACHE/embedded`` (default ``~/.cache/annsym/embedded``), created on demand."""
    from codegen.cache import cache_dir

    return cache_dir("embedded")


def _inputs_digest(target: str, precision: str, variant: str, controller: ControllerSources, plant_dir: Path) -> str:
    tc = toolchain(target)
    h = hashlib.sha256()
    h.update(json.dumps([target, precision, variant, compiler_version(tc), tc.cflags(variant)]).encode())
    files = [*controller.sources, *controller.headers, *sorted(plant_dir.iterdir())]
    files += sorted(p for p in SOURCE_DIR.iterdir() if p.suffix in (".c", ".h", ".ld", ".py"))
    for path in files:
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:20]


def build_cached(
    target: str,
    precision: str,
    variant: str,
    workdir: Path,
    *,
    controller: ControllerSources | None = None,
    scenario: Any = None,
) -> BuildResult:
    """:func:`build` into the cache: generated sources in ``workdir``, the compiled result
    reused whenever every input (sources, flags, compiler) is unchanged."""
    workdir = Path(workdir).absolute()
    src_dir = workdir / "src"
    if controller is None:
        controller = generate_controller(src_dir / "controller", precision, variant, scenario)
    generate_plant(src_dir / "plant", precision, scenario)
    key = _inputs_digest(target, precision, variant, controller, src_dir / "plant")
    out = cache_root() / f"{target}-{precision}-{variant}-{key}"
    size_json = out / "size.json"
    if size_json.exists():
        return BuildResult(
            out,
            target,
            precision,
            variant,
            out / "libannsym.a",
            out / "include",
            out / PROGRAM_NAMES[target],
            json.loads(size_json.read_text()),
        )
    partial = out.with_name(out.name + f".{os.getpid()}.tmp")
    if partial.exists():
        shutil.rmtree(partial)
    result = _build_into(partial, target, precision, variant, controller=controller, scenario=scenario)
    try:
        partial.rename(out)
    except OSError:  # a concurrent build finished first: use it
        shutil.rmtree(partial, ignore_errors=True)
    from codegen.cache import trim

    trim(keep=out)  # recorded as the cache's entry, and the cache kept within its limit
    return BuildResult(
        out, target, precision, variant, out / "libannsym.a", out / "include", out / PROGRAM_NAMES[target], result.size
    )
