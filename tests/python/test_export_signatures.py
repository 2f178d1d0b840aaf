"""Every exported function's signature in src/fmi/exports.rs against the official fmi3FunctionTypes.h
that fmpy ships: same parameter names in the same order, same types (pointer, const-ness, base type),
same return type. The header is read from the installed fmpy, never copied into the project."""

import os
import pathlib
import re

import fmpy

ROOT = pathlib.Path(__file__).resolve().parents[2]
C_BASE = {"size_t": "usize", "char": "c_char"}


def c_type(decl):
    """'const fmi3ValueReference valueReferences[]' -> ('valueReferences', '*const fmi3ValueReference')."""
    decl = decl.strip()
    is_ptr = "[]" in decl or "*" in decl
    is_const = decl.startswith("const ")
    words = re.findall(r"\w+", decl.replace("const ", " "))
    base, name = C_BASE.get(words[0], words[0]), words[-1]
    if is_ptr:
        return name, ("*const " if is_const else "*mut ") + base
    return name, base


def c_return(ret):
    ret = " ".join(ret.split())
    return {"void": "()", "const char*": "*const c_char"}.get(ret, ret)


def header_signatures():
    path = os.path.join(os.path.dirname(fmpy.__file__), "c-code", "fmi3FunctionTypes.h")
    text = re.sub(r"/\*.*?\*/", "", open(path).read(), flags=re.S)
    sigs = {}
    for ret, name, params in re.findall(r"typedef\s+([\w\s\*]+?)\s*(fmi3\w+)TYPE\s*\(([^)]*)\)\s*;", text):
        plist = [] if params.strip() in ("", "void") else [c_type(p) for p in params.split(",")]
        sigs[name] = (c_return(ret), plist)
    return sigs


def rust_params(text):
    out = []
    for p in text.split(","):
        p = " ".join(p.split())
        if not p:
            continue
        if p == "instance":
            out.append(("instance", "fmi3Instance"))
            continue
        name, ty = (s.strip() for s in p.split(":", 1))
        out.append((name, ty))
    return out


def rust_signatures():
    src = (ROOT / "src" / "fmi" / "exports.rs").read_text()
    sigs = {}
    for name, params in re.findall(r"^\s*fn (fmi3\w+)\((instance[^|]*?)\)\s*\|", src, re.M | re.S):
        sigs[name] = ("fmi3Status", rust_params(params))
    for name, params, ret in re.findall(r"static fn (fmi3\w+)\(([^)]*)\)\s*->\s*([^,]+),\s*on_panic", src, re.S):
        sigs[name] = (" ".join(ret.split()), rust_params(params))
    for name in re.findall(r"free fn (fmi3\w+)\(instance\)", src):
        sigs[name] = ("()", [("instance", "fmi3Instance")])
    # The Get/Set macros: expand their `fn $get(...)` / `fn $set(...)` templates for each invocation.
    for macro in ("get_set_supported", "get_set_unsupported"):
        body = re.search(r"macro_rules! %s \{(.*?)\n\}\n" % macro, src, re.S).group(1)
        templates = dict(re.findall(r"fn \$(get|set)\((instance[^|]*?)\)\s*\|", body, re.S))
        for args in re.findall(r"^%s!\(([^)]*)\);" % macro, src, re.M):
            get, set_, t = [a.strip() for a in args.split(",")[:3]]
            for fname, key in ((get, "get"), (set_, "set")):
                sigs[fname] = ("fmi3Status", rust_params(templates[key].replace("$t", t)))
    return sigs


def test_all_75_signatures_match_the_official_header():
    c = header_signatures()
    r = rust_signatures()
    assert len(c) == 75, sorted(c)
    assert set(r) == set(c), f"missing {sorted(set(c) - set(r))}, extra {sorted(set(r) - set(c))}"
    mismatches = [f"{n}:\n  C    {c[n]}\n  Rust {r[n]}" for n in sorted(c) if c[n] != r[n]]
    assert not mismatches, "\n".join(mismatches)


C_TO_RUST = {
    "void*": "*mut c_void", "uint32_t": "u32", "float": "f32", "double": "f64", "int8_t": "i8", "uint8_t": "u8",
    "int16_t": "i16", "uint16_t": "u16", "int32_t": "i32", "int64_t": "i64", "uint64_t": "u64",
    # C bool is taken as a byte: a Rust bool holding a byte other than 0/1 would be undefined behaviour.
    "bool": "u8",
    "char": "c_char", "const fmi3Char*": "*const fmi3Char", "const fmi3Byte*": "*const fmi3Byte",
}


def test_platform_type_aliases_match_the_official_header():
    path = os.path.join(os.path.dirname(fmpy.__file__), "c-code", "fmi3PlatformTypes.h")
    text = re.sub(r"/\*.*?\*/", "", open(path).read(), flags=re.S)
    c = {name: " ".join(ty.split()) for ty, name in re.findall(r"typedef\s+([\w\s\*]+?)\s*(fmi3\w+)\s*;", text)}
    rust_src = (ROOT / "src" / "fmi" / "abi.rs").read_text()
    rust = dict(re.findall(r"pub type (fmi3\w+) = ([^;]+);", rust_src))
    assert len(c) == 20, sorted(c)
    for name, ty in c.items():
        assert rust.get(name) == C_TO_RUST[ty], f"{name}: C {ty} -> expected {C_TO_RUST[ty]}, Rust has {rust.get(name)}"
