# DreamerV2: no exploration bonus; acts with the task actor everywhere.
name: dreamer
