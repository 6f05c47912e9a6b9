# Sourced by the probe evidence scripts (scripts/probe_{evidence,ablations,spread,long}.sh).
# EVIDENCE_PINS: the `quick` budget's values that the evidence was recorded with and that
# issue 38 changed in quick (14 held-out episodes, a train log row every 5 updates), set
# explicitly so that a rerun records and logs as the shipped evidence did.
EVIDENCE_PINS=(--set probe.heldout_episodes=14 --set log_every=5)
