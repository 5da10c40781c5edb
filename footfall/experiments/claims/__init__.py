"""The paper's claims put to a study: one row per finding the paper reports for LS against LIPM,
with the paper's figures, ours for the paper-faithful pair of configurations (ls_paper,
lipm_paper) and for today's pair (ls, lipm) with their 95 % intervals, the test of LS against LIPM
and a verdict in words from it, Holm-adjusted over each pair's claims. `verdicts` decides,
`markdown` writes the table and its six-line summary (`claims_table`, `claims_summary`, from a
study.json's content)."""
