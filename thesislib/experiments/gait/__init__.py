"""4.2.3 (beyond the thesis): gait choice by terrain and its electrical energy.

Modules, bottom up: :mod:`.budget` (every count per scale, the seeds), :mod:`.walks`
(single-terrain walks, the fall and mission rules, cached batches), :mod:`.stats` (costs per
delivered metre with intervals, the best gait per terrain), :mod:`.search` (the CPG's gait
parameters searched per terrain), :mod:`.controllers` (switching on the filtered classifier, the
oracle), :mod:`.mission` (courses with a finish line and a time budget), :mod:`.choice` (the
study, stage by stage; notebook 12 and ``bench/gait.py``) and :mod:`.profiles` (the study on
the physics profiles of :mod:`thesislib.sim.profiles`, the ablation, the recorded mission).
"""
