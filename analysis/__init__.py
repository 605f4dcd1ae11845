"""Analysis of run and sweep folders: tables, figures, reports, latency budgets, radio curves.

run_files.py    reading a run or sweep folder's files; unreadable ones are one-line ConfigErrors
plotting.py     how every figure is made and saved (Agg, constrained layout, 110 dpi PNG)
report/         `desim report DIR`: thesis tables, sections, report.md and report.html
latency/        `desim latency BUDGET.toml | RUN_DIR`: latency budgets per hop and path
radio_curves/   `desim radio SCENARIO`: reception probability, received power, airtimes
"""
