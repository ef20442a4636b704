"""The outputs layer: analysis reports, grasp files, the command line, HTML snapshots.

* :mod:`.analysis` — :func:`~prehensile.analyse`: a Grasp to a GraspReport;
* grasp files: :mod:`.document_loader` (bounded YAML/JSON reading), :mod:`.grasp_file` (the
  schema), :mod:`.spec_validator` (field checks), :mod:`.grasp_builder` (spec to Grasp);
* :mod:`.configs` — the configuration tables of ``prehensile batch``;
* :mod:`.files` — output paths checked before any work, and atomic writes;
* :mod:`.cli` — the command line;
* :mod:`.snapshot` — standalone meshcat HTML snapshots (the only meshcat user).
"""
