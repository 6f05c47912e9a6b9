"""Run directories -> tables, figures and the reproduction report (pandas + matplotlib only)."""
