"""SSP 1.0 (System Structure and Parameterization) namespaces and names shared by
`ssp_export` (flapcosim export-ssp) and `ssp_import` (flapcosim run FILE.ssp)."""

from __future__ import annotations

from xml.etree import ElementTree as ET

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "ssm": "http://ssp-standard.org/SSP1/SystemStructureParameterMapping",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
    "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd",
}
for _p, _uri in NS.items():
    ET.register_namespace(_p, _uri)  # libcosim matches the prefixes literally ("ssd:System")

BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
SSD = "SystemStructure.ssd"
PARAMETER_SET = "parameters"


def q(tag: str) -> str:
    """`ssd:System` -> `{http://...}System`."""
    prefix, _, name = tag.partition(":")
    return f"{{{NS[prefix]}}}{name}"
