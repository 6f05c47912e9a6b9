# Size preset `paper`: the values of base.yaml (SPEC), unchanged.
{}
