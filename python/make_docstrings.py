"""Python docstrings from the C++ doc comments: reads the public headers and writes a SWIG file of
%feature("docstring") lines, so that help(openmmlb.LBFluidForce.setViscosity) shows the units and
meaning written next to the C++ declaration.

    python make_docstrings.py OUTPUT.i HEADER.h [HEADER.h ...]

A doc comment is a /** ... */ block; it documents the class or the method declared right after it.
@param lines become a numpy-style Parameters section, @param[out] and @return a Returns section.
"""

import re
import sys

DECLARATION = re.compile(r"^\s*(?:static\s+|virtual\s+|explicit\s+)*(?:[\w:<>,\s\*&]+?\s+[\*&]?)?(\w+)\s*\(")
CLASS = re.compile(r"^\s*class\s+(\w+)")


def comment_text(block):
    lines = []
    for line in block.splitlines():
        line = line.strip()
        line = re.sub(r"^/\*\*\s?", "", line)
        line = re.sub(r"\s?\*/$", "", line)
        line = re.sub(r"^\*\s?", "", line)
        lines.append(line)
    while lines and not lines[0]:
        lines.pop(0)
    while lines and not lines[-1]:
        lines.pop()
    return lines


def format_docstring(lines):
    body, params, outputs, returns = [], [], [], []
    current = None
    for line in lines:
        match = re.match(r"@param\s*(\[[\w,\s]+\])?\s*(\w+)\s*(.*)", line)
        if match:
            current = [match.group(2), match.group(3)]
            # an [out] argument is returned by the Python method (SWIG)
            (outputs if match.group(1) and "out" in match.group(1) and "in" not in match.group(1) else params).append(current)
            continue
        match = re.match(r"@return\s*(.*)", line)
        if match:
            current = returns
            returns.append(match.group(1))
            continue
        if current is not None and line:
            if current is returns:
                returns.append(line)
            else:
                current[1] += " " + line
        else:
            current = None
            body.append(line)
    text = "\n".join(body).strip()
    if params:
        text += "\n\nParameters\n----------\n" + "\n".join("%s\n    %s" % (name, " ".join(desc.split())) for name, desc in params)
    if outputs:
        text += "\n\nReturns\n-------\n" + "\n".join("%s\n    %s" % (name, " ".join(desc.split())) for name, desc in outputs)
    elif returns:
        text += "\n\nReturns\n-------\n" + " ".join(" ".join(returns).split())
    return text


def docstrings(header):
    source = open(header).read()
    entries = []
    classes = []  # (position, name) of each class, to know which class a method belongs to
    for match in re.finditer(r"^\s*class\s+(\w+)[^;]*?\{", source, re.M):
        classes.append((match.start(), match.group(1)))
    for match in re.finditer(r"/\*\*(.*?)\*/", source, re.S):
        after = source[match.end():].lstrip("\n")
        first = after.splitlines()[0] if after else ""
        lines = comment_text(match.group(0))
        if not lines:
            continue
        owner = [name for position, name in classes if position < match.start()]
        cls = CLASS.match(first)
        if cls:
            entries.append(("OpenMMLB::" + cls.group(1), format_docstring(lines)))
            continue
        declaration = DECLARATION.match(first)
        if declaration and owner:
            entries.append(("OpenMMLB::%s::%s" % (owner[-1], declaration.group(1)), format_docstring(lines)))
    return entries


def main():
    output, headers = sys.argv[1], sys.argv[2:]
    merged = {}
    for header in headers:
        for name, text in docstrings(header):
            merged[name] = (merged[name] + "\n\n" + text) if name in merged and text not in merged[name] else text
    with open(output, "w") as f:
        f.write("/* Made by python/make_docstrings.py from the C++ doc comments; do not edit. */\n")
        for name, text in merged.items():
            escaped = text.replace("\\", "\\\\").replace('"', '\\"')
            f.write('%%feature("docstring") %s "%s";\n' % (name, escaped))


if __name__ == "__main__":
    main()
