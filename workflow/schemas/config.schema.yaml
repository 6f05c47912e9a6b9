$schema: "https://json-schema.org/draft/2020-12/schema"
description: Pipeline profile (config/*.yaml)
type: object
additionalProperties: false
required: [profile, envs, results]
properties:
  profile:
    type: string
    enum: [quick, paper, ci]
  envs:
    type: array
    minItems: 1
    uniqueItems: true
    items:
      type: string
      enum: [rs_lift, rs_stack, ms_faucet, ms_banana, ms_can]
  results:
    type: string
