"""The paper's claims put to a study: one row per finding the paper reports for LS against LIPM,
with the paper's figures, ours for the paper-faithful pair of configurations (ls_paper,
lipm_paper) and for today's pair (ls, lipm) with their 95 % intervals, and a verdict in words
decided only where the intervals separate. `verdicts` decides, `markdown` writes the table and its
five-line summary (`claims_table`, `claims_summary`, from a study.json's content)."""
