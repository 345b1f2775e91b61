"""What every layer may import: the infrastructure below the model, the knowledge base, the
reasoning and the adapters, which imports none of them.

* :mod:`~fdi_expert.core.files`: files written whole or not at all, output checks, hashes;
* :mod:`~fdi_expert.core.yamlio`: safe YAML loading with line numbers;
* :mod:`~fdi_expert.core.validate`: the one validator of YAML documents (file, line, key path);
* :mod:`~fdi_expert.core.jsonout`: strict JSON out;
* :mod:`~fdi_expert.core.values`: the series record, the limits on time the monitor takes and
  the numeric columns that the adapters (:mod:`fdi_expert.io`) and the reasoning share.
"""
