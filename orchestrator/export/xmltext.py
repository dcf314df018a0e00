"""XML as written into every exported file: indented, UTF-8, with the usual declaration."""
from __future__ import annotations

import io
from xml.etree.ElementTree import Element, ElementTree, indent


def xml_bytes(root: Element, space: str = "  ") -> bytes:
    indent(root, space=space)
    buf = io.BytesIO()
    ElementTree(root).write(buf, encoding="UTF-8", xml_declaration=False)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + buf.getvalue() + b"\n"
