"""The checks of a mechanism file, one module per section.

:mod:`topo.loader` reads a file and hands its parsed document to one
checker that joins these sections; each section adds its problems to the
checker's list, located ``FILE:LINE:COL``, and returns the model objects
that passed:

- :mod:`topo.loading.fields`: the checker's base, the value checks every
  section uses (mappings, numbers, pairs, names) and the messages' wording;
- :mod:`topo.loading.files`: finding a file by path or bundled name and
  reading it within the size limit;
- :mod:`topo.loading.bodies`: links, joints, points, the ground, and the
  topology (every link jointed, one connected piece);
- :mod:`topo.loading.includes`: ``include:`` entries, placed and merged;
- :mod:`topo.loading.actuators`: driven pairs, their ``toward`` and ``from``;
- :mod:`topo.loading.calibration`: the servos of ``hardware:``;
- :mod:`topo.loading.gaits`: gaits, their frames, contacts and turns.
"""
