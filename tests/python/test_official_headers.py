"""The exported C ABI against the official FMI 2.0 headers (fmi2Functions.h, fmi2FunctionTypes.h,
fmi2TypesPlatform.h as fmpy ships them in fmpy/c-code), not only against our own cbindgen header.

A C translation unit, compiled with -Wall -Wextra -Werror, includes the official headers, then the
prototypes of fmu/include/halfcar_fmi2.h (which use the standard's type names, so they are checked
against the standard's types), then assigns every function to the standard's function type
(`fmi2GetRealTYPE *p = &fmi2GetReal;`): a parameter or return type that drifts from the standard is a
"conflicting types" or "incompatible pointer" error. Our own definitions of the types, renamed
`ours_*`, are checked for the standard's sizes, and the two structs field by field (offsets).
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import fmpy
import pytest

from support.fmi import REPO

OFFICIAL = Path(fmpy.__file__).parent / "c-code"
HEADER = REPO / "fmu" / "include" / "halfcar_fmi2.h"


def official_functions() -> list[tuple[str, str]]:
    """(function type, function) for every function fmi2Functions.h declares."""
    text = (OFFICIAL / "fmi2Functions.h").read_text()
    return re.findall(r"FMI2_Export\s+(fmi2\w+TYPE)\s+(fmi2\w+)\s*;", text)


def split_header() -> tuple[str, list[str]]:
    """Our header's type definitions (comments and #defines dropped) and its function prototypes."""
    text = HEADER.read_text()
    body = text.split("#include <stddef.h>", 1)[1].rsplit("#endif", 1)[0]
    body = re.sub(r"/\*.*?\*/", "", body, flags=re.S)
    body = re.sub(r"(?m)^#.*$", "", body)
    chunks = [c.strip() for c in body.split(";")]
    prototypes = [c + ";" for c in chunks if re.search(r"\bfmi2\w+\(", c) and not c.startswith("typedef")]
    types = body[:body.index(prototypes[0][:-1])]
    return types, prototypes


def test_every_standard_function_is_exported_with_the_standard_signature(tmp_path):
    assert HEADER.is_file(), f"{HEADER} missing: run `cargo build --release` first"
    cc = shutil.which("cc")
    assert cc, "no C compiler (cc) on PATH"
    functions = official_functions()
    assert len(functions) == 44, functions  # FMI 2.0: 44 functions (common, ME, CS)
    types, prototypes = split_header()
    declared = {re.search(r"\b(fmi2\w+)\(", p).group(1) for p in prototypes}
    assert {f for _, f in functions} <= declared, sorted({f for _, f in functions} - declared)

    ours = re.sub(r"\bfmi2(\w+)", r"ours_fmi2\1", types)
    scalars = re.findall(r"typedef [^;{(]*?\b(fmi2\w+);", types)
    structs = {name: re.findall(r"\b(\w+);", body)
               for body, name in re.findall(r"typedef struct\s*\{([^}]*)\}\s*(fmi2\w+);", types)}
    assert set(structs) == {"fmi2CallbackFunctions", "fmi2EventInfo"}, structs
    checks = [f'_Static_assert(sizeof(ours_{t}) == sizeof({t}), "size of {t}");' for t in scalars]
    for name, fields in structs.items():
        checks.append(f'_Static_assert(sizeof(ours_{name}) == sizeof({name}), "size of {name}");')
        checks += [f'_Static_assert(offsetof(ours_{name}, {f}) == offsetof({name}, {f}), "{name}.{f}");'
                   for f in fields]
    assignments = [f"{t} *const check_{f} = &{f};" for t, f in functions]
    source = "\n".join(["#include <stddef.h>", '#include "fmi2Functions.h"', "", "/* halfcar_fmi2.h prototypes */",
                        *prototypes, "", "/* halfcar_fmi2.h types, renamed */", ours, *checks, "",
                        "/* every function as the standard's function type */", *assignments, ""])
    c_file = tmp_path / "official_headers.c"
    c_file.write_text(source)
    cmd = [cc, "-std=c11", "-Wall", "-Wextra", "-Werror", "-I", str(OFFICIAL), "-c", "-o",
           str(tmp_path / "official_headers.o"), str(c_file)]
    p = subprocess.run(cmd, capture_output=True, text=True)
    assert p.returncode == 0, f"{' '.join(cmd)}\n{p.stderr}\n--- {c_file}:\n{source}"
    print(f"{len(functions)} functions checked against {OFFICIAL}, {len(scalars)} types, "
          f"{sum(len(f) for f in structs.values())} struct fields")


def test_the_check_catches_a_drifted_signature(tmp_path):
    """The same compile with one parameter type changed in our prototypes must fail (the test above
    can fail)."""
    cc = shutil.which("cc")
    _, prototypes = split_header()
    drifted = [p.replace("size_t nvr", "int nvr", 1) if "fmi2GetReal(" in p else p for p in prototypes]
    assert drifted != prototypes
    source = "\n".join(['#include "fmi2Functions.h"', *drifted, "fmi2GetRealTYPE *const check = &fmi2GetReal;", ""])
    c_file = tmp_path / "drifted.c"
    c_file.write_text(source)
    p = subprocess.run([cc, "-std=c11", "-Wall", "-Werror", "-I", str(OFFICIAL), "-c", "-o",
                        str(tmp_path / "drifted.o"), str(c_file)], capture_output=True, text=True)
    assert p.returncode != 0 and "fmi2GetReal" in p.stderr, p.stderr
