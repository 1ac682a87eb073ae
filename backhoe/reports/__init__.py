"""Reports: the Report object and its table/JSON/CSV rendering, the builders of each command's report,
plots (plots only draw)."""
