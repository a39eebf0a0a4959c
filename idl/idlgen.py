#!/usr/bin/env python3
"""Generates, from idl/*.idl, what the tools need to handle every topic without hand-written code:
JSON conversion both ways (to_json / from_json, enums by name), enum name tables, and a type
description (each struct's fields with their IDL type, key flag and the unit comment).

Reads the subset of IDL Meridian uses: modules, enums, structs, @key, primitive types, string,
fixed arrays, bounded sequences, nested struct and enum members, // comments. Anything else is an
error naming file:line, so the generator cannot silently drop a field.

  idlgen.py --out DIR file.idl ...   writes DIR/idl_json.hpp, DIR/idl_json.cpp, DIR/idl_types.cpp
"""
import argparse
import os
import re
import sys

PRIMITIVES = {
    "boolean": ("bool", "bool"),
    "octet": ("uint8_t", "uint8"),
    "char": ("char", "char"),
    "short": ("int16_t", "int16"),
    "unsigned short": ("uint16_t", "uint16"),
    "long": ("int32_t", "int32"),
    "unsigned long": ("uint32_t", "uint32"),
    "long long": ("int64_t", "int64"),
    "unsigned long long": ("uint64_t", "uint64"),
    "float": ("float", "float"),
    "double": ("double", "double"),
    "string": ("std::string", "string"),
}


class IdlError(Exception):
    pass


class Field:
    def __init__(self, name, base, array, seq_bound, is_seq, key, comment, where):
        self.name = name
        self.base = base          # primitive IDL name, or a scoped enum/struct name
        self.array = array        # fixed length, or 0
        self.is_seq = is_seq
        self.seq_bound = seq_bound  # 0 = unbounded
        self.key = key
        self.comment = comment
        self.where = where
        self.kind = None          # filled by resolve(): primitive kind, "enum" or "struct"
        self.cpp = None           # C++ element type


class Struct:
    def __init__(self, scope, name, comment, where):
        self.scope = scope
        self.name = name
        self.comment = comment
        self.where = where
        self.fields = []

    @property
    def full(self):
        return "::".join(self.scope + [self.name])


class Enum:
    def __init__(self, scope, name, values, comment, where):
        self.scope = scope
        self.name = name
        self.values = values
        self.comment = comment
        self.where = where

    @property
    def full(self):
        return "::".join(self.scope + [self.name])


TOKEN = re.compile(r"\s*(?:(//[^\n]*)|(@\w+)|([A-Za-z_]\w*(?:::[A-Za-z_]\w*)*)|(\d+)|(::|[{};<>,\[\]=()]))")


def tokenize(path, text):
    """Tokens as (kind, value, line); comments kept with their line."""
    out = []
    for lineno, raw in enumerate(text.split("\n"), 1):
        line = raw
        if line.lstrip().startswith("#"):
            continue
        pos = 0
        while pos < len(line):
            if line[pos:].strip() == "":
                break
            m = TOKEN.match(line, pos)
            if not m or m.end() == pos:
                raise IdlError(f"{path}:{lineno}: cannot read '{line[pos:].strip()}'")
            pos = m.end()
            if m.group(1):
                out.append(("comment", m.group(1)[2:].strip(), lineno))
            elif m.group(2):
                out.append(("annot", m.group(2)[1:], lineno))
            elif m.group(3):
                out.append(("ident", m.group(3), lineno))
            elif m.group(4):
                out.append(("num", int(m.group(4)), lineno))
            else:
                out.append(("punct", m.group(5), lineno))
    return out


class Parser:
    def __init__(self, path, tokens):
        self.path = os.path.basename(path)
        self.toks = tokens
        self.i = 0
        self.pending_comments = []  # comment lines before the next declaration

    def err(self, msg, line=None):
        if line is None:
            line = self.toks[min(self.i, len(self.toks) - 1)][2] if self.toks else 0
        return IdlError(f"{self.path}:{line}: {msg}")

    def peek(self, skip_comments=True):
        j = self.i
        while j < len(self.toks) and skip_comments and self.toks[j][0] == "comment":
            j += 1
        return self.toks[j] if j < len(self.toks) else ("eof", None, 0)

    def comments(self):
        """Consumes comment tokens, returning their text."""
        got = []
        while self.i < len(self.toks) and self.toks[self.i][0] == "comment":
            got.append(self.toks[self.i])
            self.i += 1
        return got

    def next(self):
        self.comments()
        if self.i >= len(self.toks):
            raise self.err("unexpected end of file")
        t = self.toks[self.i]
        self.i += 1
        return t

    def expect(self, value):
        t = self.next()
        if t[1] != value:
            raise self.err(f"expected '{value}', found '{t[1]}'", t[2])
        return t

    def parse(self, scope, structs, enums):
        while True:
            doc = [c[1] for c in self.comments()]
            t = self.peek()
            if t[0] == "eof" or t[1] == "}":
                return
            kw = self.next()
            if kw[1] == "module":
                name = self.next()[1]
                self.expect("{")
                self.parse(scope + [name], structs, enums)
                self.expect("}")
                self.expect(";")
            elif kw[1] == "enum":
                name = self.next()[1]
                self.expect("{")
                values = []
                while True:
                    v = self.next()
                    if v[0] != "ident":
                        raise self.err(f"enum {name}: expected an enumerator, found '{v[1]}'", v[2])
                    values.append(v[1])
                    sep = self.next()
                    if sep[1] == "}":
                        break
                    if sep[1] != ",":
                        raise self.err(f"enum {name}: expected ',' or '}}'", sep[2])
                self.expect(";")
                enums.append(Enum(scope, name, values, " ".join(doc), f"{self.path}:{kw[2]}"))
            elif kw[1] == "struct":
                name = self.next()[1]
                s = Struct(scope, name, " ".join(doc), f"{self.path}:{kw[2]}")
                self.expect("{")
                while self.peek()[1] != "}":
                    s.fields.append(self.field(name))
                self.expect("}")
                self.expect(";")
                structs.append(s)
            else:
                raise self.err(f"unsupported declaration '{kw[1]}'", kw[2])

    def field(self, struct_name):
        key = False
        t = self.next()
        while t[0] == "annot":
            if t[1] == "key":
                key = True
            else:
                raise self.err(f"{struct_name}: unsupported annotation @{t[1]}", t[2])
            t = self.next()
        line = t[2]
        is_seq, bound = False, 0
        if t[1] == "sequence":
            is_seq = True
            self.expect("<")
            base = self.type_name(self.next())
            sep = self.next()
            if sep[1] == ",":
                b = self.next()
                if b[0] != "num":
                    raise self.err(f"{struct_name}: sequence bound must be a number", b[2])
                bound = b[1]
                self.expect(">")
            elif sep[1] != ">":
                raise self.err(f"{struct_name}: expected ',' or '>' in sequence", sep[2])
        else:
            base = self.type_name(t)
        name_tok = self.next()
        if name_tok[0] != "ident":
            raise self.err(f"{struct_name}: expected a member name, found '{name_tok[1]}'", name_tok[2])
        if name_tok[1].startswith("_"):
            # An escaped identifier (IDL 7.2.3: "_component" is the member "component", a keyword otherwise).
            name_tok = (name_tok[0], name_tok[1][1:], name_tok[2])
        array = 0
        if self.peek()[1] == "[":
            self.next()
            n = self.next()
            if n[0] != "num":
                raise self.err(f"{struct_name}.{name_tok[1]}: array length must be a number", n[2])
            array = n[1]
            self.expect("]")
            if self.peek()[1] == "[":
                raise self.err(f"{struct_name}.{name_tok[1]}: multi-dimensional arrays are not supported")
        semi = self.next()
        if semi[1] != ";":
            raise self.err(f"{struct_name}.{name_tok[1]}: expected ';'", semi[2])
        # The member's comment: the rest of its own line.
        comment = ""
        if self.i < len(self.toks) and self.toks[self.i][0] == "comment" and self.toks[self.i][2] == semi[2]:
            comment = self.toks[self.i][1]
            self.i += 1
        if is_seq and array:
            raise self.err(f"{struct_name}.{name_tok[1]}: arrays of sequences are not supported", line)
        return Field(name_tok[1], base, array, bound, is_seq, key, comment, f"{self.path}:{line}")

    def type_name(self, t):
        if t[0] != "ident":
            raise self.err(f"expected a type, found '{t[1]}'", t[2])
        v = t[1]
        if v == "unsigned":
            v2 = self.next()[1]
            if v2 == "long" and self.peek()[1] == "long":
                self.next()
                return "unsigned long long"
            return "unsigned " + v2
        if v == "long" and self.peek()[1] == "long":
            self.next()
            return "long long"
        return v


def resolve(structs, enums):
    by_name = {}
    for s in structs:
        by_name[s.name] = ("struct", s)
        by_name[s.full] = ("struct", s)
    for e in enums:
        by_name[e.name] = ("enum", e)
        by_name[e.full] = ("enum", e)
    seen = set()
    for s in structs:
        if s.full in seen:
            raise IdlError(f"{s.where}: struct {s.full} defined twice")
        seen.add(s.full)
        lower = set()
        for f in s.fields:
            if f.name.lower() in lower:
                raise IdlError(f"{f.where}: {s.name}.{f.name}: IDL names are case-insensitive; duplicate")
            lower.add(f.name.lower())
            if f.base in PRIMITIVES:
                f.kind = PRIMITIVES[f.base][1]
                f.cpp = PRIMITIVES[f.base][0]
            elif f.base in by_name:
                kind, decl = by_name[f.base]
                f.kind = kind
                f.cpp = decl.full
                f.decl = decl
            else:
                raise IdlError(f"{f.where}: {s.name}.{f.name}: unknown type '{f.base}'")


def idl_type_text(f):
    base = f.base
    if f.is_seq:
        base = f"sequence<{base}, {f.seq_bound}>" if f.seq_bound else f"sequence<{base}>"
    return base + (f"[{f.array}]" if f.array else "")


def cstr(s):
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def flattened_idl(paths):
    """Per IDL file (by base name), the self-contained IDL text of it and everything it includes, each file
    once and included ones first, preprocessor lines left out: the schema an outside decoder parses (an
    MCAP channel's omgidl schema)."""
    texts = {}
    for path in paths:
        with open(path) as fh:
            texts[os.path.basename(path)] = fh.read()
    out = {}
    for name in texts:
        order, seen = [], set()

        def visit(n):
            if n in seen:
                return
            seen.add(n)
            if n not in texts:
                raise IdlError(f"{name}: includes {n}, which is not among the IDL files")
            for inc in re.findall(r'^\s*#\s*include\s+"([^"]+)"', texts[n], re.M):
                visit(inc)
            order.append(n)

        visit(name)
        body = []
        for n in order:
            body.append(f"// {n}")
            body.extend(l for l in texts[n].splitlines() if not l.lstrip().startswith("#"))
        out[name] = "\n".join(body) + "\n"
    return out


def generate(structs, enums, out_dir, headers, schemas):
    hpp = []
    hpp.append("// Generated by idl/idlgen.py from idl/*.idl. Do not edit.")
    hpp.append("#pragma once")
    hpp.append("#include <nlohmann/json.hpp>")
    hpp.append("#include <string>")
    hpp.append("#include <string_view>")
    for h in headers:
        hpp.append(f'#include "{h}"')
    namespaces = sorted({tuple(x.scope) for x in structs + enums})
    for ns in namespaces:
        hpp.append(f"namespace {'::'.join(ns)} {{")
        for e in enums:
            if tuple(e.scope) != ns:
                continue
            hpp.append(f"/// The enumerator's IDL name; \"\" when out of range.")
            hpp.append(f"const char* to_string({e.name} v);")
            hpp.append(f"/// Parses an enumerator by IDL name; false when unknown.")
            hpp.append(f"bool from_string(std::string_view text, {e.name}& v);")
            hpp.append(f"void to_json(nlohmann::json& j, const {e.name}& v);")
            hpp.append(f"void from_json(const nlohmann::json& j, {e.name}& v);")
        for s in structs:
            if tuple(s.scope) != ns:
                continue
            hpp.append(f"void to_json(nlohmann::json& j, const {s.name}& x);")
            hpp.append(f"/// Every key must name a field; a field left out keeps its value. Throws")
            hpp.append(f"/// meridian::idl::JsonError naming the field path.")
            hpp.append(f"void from_json(const nlohmann::json& j, {s.name}& x);")
        hpp.append("}  // namespace " + "::".join(ns))
    with open(os.path.join(out_dir, "idl_json.hpp.tmp"), "w") as fh:
        fh.write("\n".join(hpp) + "\n")

    cpp = []
    cpp.append("// Generated by idl/idlgen.py from idl/*.idl. Do not edit.")
    cpp.append('#include "idl_json.hpp"')
    cpp.append('#include "idl/json_support.hpp"')
    for ns in namespaces:
        cpp.append(f"namespace {'::'.join(ns)} {{")
        for e in enums:
            if tuple(e.scope) != ns:
                continue
            cpp.append(f"const char* to_string({e.name} v) {{")
            cpp.append("  switch (v) {")
            for v in e.values:
                cpp.append(f"    case {v}: return {cstr(v)};")
            cpp.append("  }")
            cpp.append('  return "";')
            cpp.append("}")
            cpp.append(f"bool from_string(std::string_view text, {e.name}& v) {{")
            for v in e.values:
                cpp.append(f"  if (text == {cstr(v)}) {{ v = {v}; return true; }}")
            cpp.append("  return false;")
            cpp.append("}")
            cpp.append(f"void to_json(nlohmann::json& j, const {e.name}& v) {{")
            cpp.append("  const char* s = to_string(v);")
            cpp.append("  if (*s) j = s; else j = static_cast<std::int64_t>(v);")
            cpp.append("}")
            cpp.append(f"void from_json(const nlohmann::json& j, {e.name}& v) {{")
            cpp.append(f"  meridian::idl::enum_from_json(j, v, {cstr(e.full)}, [](std::string_view t, {e.name}& x) {{ return from_string(t, x); }});")
            cpp.append("}")
        for s in structs:
            if tuple(s.scope) != ns:
                continue
            cpp.append(f"void to_json(nlohmann::json& j, const {s.name}& x) {{")
            cpp.append("  j = nlohmann::json::object();")
            for f in s.fields:
                cpp.append(f"  j[{cstr(f.name)}] = x.{f.name}();")
            cpp.append("}")
            cpp.append(f"void from_json(const nlohmann::json& j, {s.name}& x) {{")
            cpp.append(f"  meridian::idl::expect_object(j, {cstr(s.full)});")
            names = ", ".join(cstr(f.name) for f in s.fields)
            cpp.append(f"  static const char* const kFields[] = {{{names}}};")
            cpp.append(f"  meridian::idl::refuse_unknown(j, kFields, {cstr(s.full)});")
            for f in s.fields:
                cpp.append(f"  if (j.contains({cstr(f.name)})) {{")
                if f.is_seq:
                    cpp.append(
                        f"    meridian::idl::field_scope fs({cstr(f.name)});"
                        f" meridian::idl::sequence_from_json(j.at({cstr(f.name)}), x.{f.name}(), {f.seq_bound});")
                elif f.array:
                    cpp.append(
                        f"    meridian::idl::field_scope fs({cstr(f.name)});"
                        f" meridian::idl::array_from_json(j.at({cstr(f.name)}), x.{f.name}());")
                else:
                    cpp.append(
                        f"    meridian::idl::field_scope fs({cstr(f.name)});"
                        f" meridian::idl::value_from_json(j.at({cstr(f.name)}), x.{f.name}());")
                cpp.append("  }")
            cpp.append("}")
        cpp.append("}  // namespace " + "::".join(ns))
    with open(os.path.join(out_dir, "idl_json.cpp.tmp"), "w") as fh:
        fh.write("\n".join(cpp) + "\n")

    # Type descriptions.
    ti = []
    ti.append("// Generated by idl/idlgen.py from idl/*.idl. Do not edit.")
    ti.append('#include "idl/type_info.hpp"')
    ti.append("namespace meridian::idl {")
    ti.append("namespace {")
    kinds = {
        "bool": "kBool", "uint8": "kUInt8", "char": "kChar", "int16": "kInt16", "uint16": "kUInt16",
        "int32": "kInt32", "uint32": "kUInt32", "int64": "kInt64", "uint64": "kUInt64",
        "float": "kFloat", "double": "kDouble", "string": "kString", "enum": "kEnum", "struct": "kStruct",
    }
    for i, s in enumerate(structs):
        ti.append(f"const FieldInfo kFields{i}[] = {{")
        for f in s.fields:
            ti.append(
                f"    {{{cstr(f.name)}, FieldKind::{kinds[f.kind]}, {cstr(f.cpp if f.kind in ('enum', 'struct') else f.base)}, "
                f"{cstr(idl_type_text(f))}, {f.array}u, {'true' if f.is_seq else 'false'}, {f.seq_bound}u, "
                f"{'true' if f.key else 'false'}, {cstr(f.comment)}}},")
        ti.append("};")
    for i, e in enumerate(enums):
        ti.append(f"const char* const kValues{i}[] = {{{', '.join(cstr(v) for v in e.values)}}};")
    ti.append("}  // namespace")
    ti.append("const StructInfo kStructs[] = {")
    for i, s in enumerate(structs):
        schema = schemas[s.where.split(":")[0]]
        ti.append(f"    {{{cstr(s.full)}, {cstr(s.where)}, {cstr(s.comment)}, kFields{i}, {len(s.fields)}u, "
                  f"{cstr(schema).replace(chr(10), chr(92) + 'n')}}},")
    ti.append("};")
    ti.append("const EnumInfo kEnums[] = {")
    for i, e in enumerate(enums):
        ti.append(f"    {{{cstr(e.full)}, {cstr(e.where)}, {cstr(e.comment)}, kValues{i}, {len(e.values)}u}},")
    ti.append("};")
    ti.append(f"const std::size_t kStructCount = {len(structs)};")
    ti.append(f"const std::size_t kEnumCount = {len(enums)};")
    ti.append("}  // namespace meridian::idl")
    with open(os.path.join(out_dir, "idl_types.cpp.tmp"), "w") as fh:
        fh.write("\n".join(ti) + "\n")


def replace_if_changed(out_dir, name):
    tmp = os.path.join(out_dir, name + ".tmp")
    dst = os.path.join(out_dir, name)
    new = open(tmp).read()
    if os.path.exists(dst) and open(dst).read() == new:
        os.remove(tmp)
        return
    os.replace(tmp, dst)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("idl", nargs="+")
    a = ap.parse_args()
    structs, enums, headers = [], [], []
    try:
        for path in a.idl:
            with open(path) as fh:
                text = fh.read()
            Parser(path, tokenize(os.path.basename(path), text)).parse([], structs, enums)
            headers.append(os.path.splitext(os.path.basename(path))[0] + ".h")
        resolve(structs, enums)
        schemas = flattened_idl(a.idl)
    except (IdlError, OSError) as e:
        print(f"idlgen: {e}", file=sys.stderr)
        return 1
    os.makedirs(a.out, exist_ok=True)
    generate(structs, enums, a.out, headers, schemas)
    for n in ("idl_json.hpp", "idl_json.cpp", "idl_types.cpp"):
        replace_if_changed(a.out, n)
    return 0


if __name__ == "__main__":
    sys.exit(main())
