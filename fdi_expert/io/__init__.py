"""The adapters: the edges where text, files and bus frames become arrays and back. CSV and
Parquet series (:mod:`~fdi_expert.io.series`, :mod:`~fdi_expert.io.parquet`), JSON snapshots
(:mod:`~fdi_expert.io.snapshot`) and the SAE J1939 bus and logs (:mod:`~fdi_expert.io.j1939`,
with its database ``j1939.dbc``).

The model, the knowledge base, the reasoning and the monitor import none of them (the diagnosis
takes its snapshot through :mod:`~fdi_expert.io.snapshot`); what they share with the adapters
(files, YAML, validation, JSON, the series record and numeric columns) is in
:mod:`fdi_expert.core`."""
