# JSON Schema (draft 2020-12) of a coop study file: config/studies/<name>.yaml.
# A study is one base request on a scenario and what varies over its
# variants: object pose components of the start or goal (m, rad), a system
# parameter (the object's mass, an arm's base position, a joint limit) or a
# request setting, each over listed values or a range; or explicit requests.
# additionalProperties: false everywhere, so a typo in a key is rejected.
$schema: https://json-schema.org/draft/2020-12/schema
title: coop study
type: object
additionalProperties: false
required: [study]
properties:
  study:
    type: object
    additionalProperties: false
    required: [name, scenario]
    properties:
      name: {type: string, pattern: "^[A-Za-z0-9_]+$"}
      description: {type: string}
      scenario: {type: string, description: "the base scenario (its system, start, goal and settings)"}
      criterion: {enum: [min_time, time_torque, time_torque_power]}
      mode: {enum: [dynamic, kinematic]}
      max_iterations: {type: integer, minimum: 1, maximum: 100000}
      max_seconds: {type: number, exclusiveMinimum: 0, maximum: 600}
      seed: {type: integer, minimum: 0, description: "the planner's seed, the same for every variant"}
      sampling:
        enum: [grid, random]
        description: "grid: every combination of the varied values (ranges need steps); random: samples draws, uniform over each range"
      samples: {type: integer, minimum: 1, maximum: 1000000}
      sampling_seed: {type: integer, minimum: 0}
      vary:
        type: object
        minProperties: 1
        additionalProperties: false
        patternProperties:
          "^(start|goal)\\.(x|y|z|roll|pitch|yaw)$": {$ref: "#/$defs/values"}
          "^object\\.mass$": {$ref: "#/$defs/values"}
          "^arms\\.[A-Za-z0-9_]+\\.base\\.(x|y|z)$": {$ref: "#/$defs/values"}
          "^arms\\.[A-Za-z0-9_]+\\.joints\\.[A-Za-z0-9_]+\\.(effort|velocity|acceleration)$": {$ref: "#/$defs/values"}
          "^(mu|alpha)$": {$ref: "#/$defs/values"}
      requests:
        type: array
        minItems: 1
        description: "explicit variants: each sets some of the keys vary allows, to one value"
        items:
          type: object
          minProperties: 1
          additionalProperties: false
          patternProperties:
            "^(start|goal)\\.(x|y|z|roll|pitch|yaw)$": {type: number}
            "^object\\.mass$": {type: number, exclusiveMinimum: 0}
            "^arms\\.[A-Za-z0-9_]+\\.base\\.(x|y|z)$": {type: number}
            "^arms\\.[A-Za-z0-9_]+\\.joints\\.[A-Za-z0-9_]+\\.(effort|velocity|acceleration)$": {type: number, exclusiveMinimum: 0}
            "^(mu|alpha)$": {type: number}
    oneOf:
      - required: [vary]
        not: {required: [requests]}
      - required: [requests]
        not: {required: [vary]}
$defs:
  values:
    type: object
    additionalProperties: false
    description: "values: [v1, v2, ...], or range: [lo, hi] with steps (grid, both ends included) or drawn (random)"
    properties:
      values: {type: array, minItems: 1, items: {type: number}}
      range: {type: array, minItems: 2, maxItems: 2, items: {type: number}}
      steps: {type: integer, minimum: 2, maximum: 10000}
    oneOf:
      - required: [values]
        not: {anyOf: [{required: [range]}, {required: [steps]}]}
      - required: [range]
        not: {required: [values]}
