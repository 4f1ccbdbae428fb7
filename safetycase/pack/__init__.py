"""The audit pack's parts: what it holds (model), its sheets and front matter, the writers of
its three formats (XLSX, HTML, PDF) and the export that stages them (see `audit_pack`)."""
