"""Interchange: what leaves topo for the workshop and other tools, and what comes in.

- :mod:`topo.interchange.plates`: links as plates with holes (shared geometry);
- :mod:`topo.interchange.dxf` and :mod:`topo.interchange.svg`: the plates as
  a DXF (ezdxf) or SVG (plain XML) cutting sheet;
- :mod:`topo.interchange.expression`: the grammar of pyslvs mechanism
  expressions, a located parser;
- :mod:`topo.interchange.pyslvs`: pyslvs mechanism expressions and
  Pyslvs-UI project files to and from topo files;
- :mod:`topo.interchange.curves`: point paths over a sweep or along a gait
  as CSV rows;
- :mod:`topo.interchange.output`: files written whole or not at all.
"""
