"""Sub-commands of the ``mfmlab`` CLI that belong to no single subpackage (see ``mfmlab.cli``)."""
