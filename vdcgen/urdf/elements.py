"""The XML of a URDF as an element tree with the line of every element, read within the limits
of vdcgen.guards: size, no DOCTYPE (so no entities: no billion laughs, no external files),
element depth and count."""
from __future__ import annotations

import xml.parsers.expat
from dataclasses import dataclass, field

from ..errors import SpecError, clip
from ..guards import MAX_DEPTH, MAX_FILE_BYTES, MAX_NODES, depth_problem, size_problem


@dataclass
class Element:
    tag: str
    attrib: dict
    line: int
    children: list = field(default_factory=list)

    def find(self, tag):
        return next((c for c in self.children if c.tag == tag), None)

    def findall(self, tag):
        return [c for c in self.children if c.tag == tag]


def parse_xml(text: str, file: str) -> Element:
    """The element tree of a URDF, within the limits of vdcgen.guards; no DTD, so no entities."""
    if len(text) > MAX_FILE_BYTES:
        raise SpecError(file, "<file>", f"has {len(text)} characters", f"a URDF of at most {MAX_FILE_BYTES} bytes")
    parser = xml.parsers.expat.ParserCreate()
    parser.SetParamEntityParsing(xml.parsers.expat.XML_PARAM_ENTITY_PARSING_NEVER)
    stack: list[Element] = []
    root: list[Element] = []
    count = [0]

    def start(tag, attrib):
        el = Element(tag, dict(attrib), parser.CurrentLineNumber)
        count[0] += 1
        path = "/".join(clip(e.tag, 40) for e in stack + [el])
        problem = depth_problem(len(stack) + 1) or size_problem(count[0], "elements")
        if problem:
            raise SpecError(file, f"<{path}>", problem, f"at most {MAX_DEPTH} levels and {MAX_NODES} elements",
                            el.line)
        if stack:
            stack[-1].children.append(el)
        else:
            root.append(el)
        stack.append(el)

    def end(tag):
        stack.pop()

    def doctype(*args):
        raise SpecError(file, "<document>", "has a DOCTYPE declaration (no DTDs or entities)",
                        "a plain URDF XML file", parser.CurrentLineNumber)

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.StartDoctypeDeclHandler = doctype
    parser.EntityDeclHandler = doctype          # (only inside a DOCTYPE; never reached)
    try:
        parser.Parse(text, True)
    except xml.parsers.expat.ExpatError as err:
        raise SpecError(file, "<document>", f"is not well-formed XML ({xml.parsers.expat.ErrorString(err.code)}, "
                        f"column {err.offset + 1})", "a URDF file: XML with a <robot> root element",
                        err.lineno) from None
    if not root:
        raise SpecError(file, "<document>", "has no XML element", "a <robot> root element", 1)
    if root[0].tag != "robot":
        raise SpecError(file, f"<{clip(root[0].tag, 40)}>", f"the root element is <{clip(root[0].tag, 40)}>",
                        "a URDF file whose root element is <robot>", root[0].line)
    return root[0]
