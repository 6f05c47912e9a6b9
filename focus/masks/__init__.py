"""Object masks for recorded episodes: labelled frames, mask sources (`given`, `colour`,
`sam2`) behind one interface, and the mask files written next to the episodes."""
