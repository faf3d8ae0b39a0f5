# JSON Schema (draft 2020-12) of a coop system file: config/systems/<name>.yaml.
# Units: SI (m, kg, kg.m^2, rad, s, N.m). Frames: world W; planar systems live
# in the world x-y plane with every joint axis along world z; spatial systems
# (planar: false) take their arms from URDF files.
# additionalProperties: false everywhere, so a typo in a key is rejected.
$schema: https://json-schema.org/draft/2020-12/schema
title: coop system
type: object
additionalProperties: false
required: [system, scenarios]
properties:
  system:
    type: object
    additionalProperties: false
    required: [name, planar, gravity, arms, object, grasps]
    properties:
      name: {$ref: "#/$defs/name"}
      description: {type: string}
      planar: {type: boolean, description: "true: arms and object move in the world x-y plane; false: spatial (URDF arms)"}
      gravity:
        description: "gravity vector in the world frame, m/s^2 (SCARA arms: along z, no joint torque)"
        $ref: "#/$defs/vec3"
      arms:
        type: array
        minItems: 2
        maxItems: 2
        items:
          if: {type: object, required: [urdf]}
          then: {$ref: "#/$defs/urdf_arm"}
          else: {$ref: "#/$defs/planar_arm"}
      object: {$ref: "#/$defs/object"}
      grasps:
        type: array
        minItems: 2
        maxItems: 2
        items: {$ref: "#/$defs/grasp"}
      environment:
        description: "fixed obstacles of the workcell (every scenario of the system); planar systems: their cross-section with the plane"
        type: array
        items: {$ref: "#/$defs/obstacle"}
      allowed_contacts:
        description: "pairs of collision bodies that may touch and are not checked, each [a, b]: an arm name (all its links), <arm>/<link> (planar: link1, link2, ...; URDF: the URDF's link name), the object's name or an obstacle's name. Adjacent links of one arm and each grasping link with the object are never checked"
        type: array
        items: {type: array, items: {type: string}, minItems: 2, maxItems: 2}
  scenarios:
    type: array
    minItems: 1
    items: {$ref: "#/$defs/scenario"}
$defs:
  name: {type: string, pattern: "^[A-Za-z][A-Za-z0-9_]*$"}
  number: {type: number}
  positive: {type: number, exclusiveMinimum: 0}
  nonnegative: {type: number, minimum: 0}
  vec3:
    type: array
    items: {type: number}
    minItems: 3
    maxItems: 3
  pose:
    description: "pose, m and rad: translation (x, y, z), rotation Rz(yaw) Ry(pitch) Rx(roll) (URDF rpy); planar systems use x, y, yaw only"
    type: object
    additionalProperties: false
    properties:
      x: {type: number}
      y: {type: number}
      z: {type: number}
      roll: {type: number}
      pitch: {type: number}
      yaw: {type: number}
  planar_link:
    type: object
    additionalProperties: false
    required: [length, com, mass, izz]
    properties:
      length: {$ref: "#/$defs/positive", description: "joint-to-joint length L, m"}
      radius: {$ref: "#/$defs/nonnegative", description: "collision radius, m: the link is a capsule of this radius from its joint to the next (absent: the link is not checked for collisions)"}
      com:
        description: "centre of mass from the link's joint, m: a number (along the link, the thesis's Xg) or [x, y] in the link frame"
        oneOf:
          - {type: number}
          - {type: array, items: {type: number}, minItems: 2, maxItems: 2}
      mass: {$ref: "#/$defs/positive", description: "kg"}
      izz: {$ref: "#/$defs/positive", description: "inertia about the centre of mass, axis z, kg.m^2"}
  joint:
    type: object
    additionalProperties: false
    required: [name, lower, upper, velocity, effort]
    properties:
      name: {$ref: "#/$defs/name"}
      lower: {type: number, description: "position limit, rad"}
      upper: {type: number, description: "position limit, rad"}
      velocity: {$ref: "#/$defs/positive", description: "max |velocity|, rad/s"}
      acceleration:
        description: "max |acceleration|, rad/s^2 (null: none)"
        oneOf: [{type: "null"}, {$ref: "#/$defs/positive"}]
      effort: {$ref: "#/$defs/positive", description: "max |torque|, N.m"}
  planar_arm:
    type: object
    additionalProperties: false
    required: [name, base, links, joints]
    properties:
      name: {$ref: "#/$defs/name"}
      base: {$ref: "#/$defs/pose", description: "base placement in the world"}
      links: {type: array, minItems: 1, maxItems: 6, items: {$ref: "#/$defs/planar_link"}}
      joints: {type: array, minItems: 1, maxItems: 6, items: {$ref: "#/$defs/joint"}}
      tool: {$ref: "#/$defs/pose", description: "tool frame relative to the end of the last link"}
  urdf_arm:
    type: object
    additionalProperties: false
    required: [name, urdf, tip]
    properties:
      name: {$ref: "#/$defs/name"}
      urdf:
        description: "the URDF: {package, file} found under an installed package's share/ (example-robot-data: file robots/...), or {file} relative to the config directory"
        type: object
        additionalProperties: false
        required: [file]
        properties:
          package: {type: string}
          file: {type: string}
      tip: {type: string, description: "URDF link at the end of the arm; the chain runs from the root link to it, other joints are locked at 0"}
      root: {type: string, description: "URDF link where the arm starts (default: the URDF's root link); it is placed at base"}
      prefix: {type: string, description: "prepended to the URDF's joint names (two copies of one robot need distinct names)"}
      base: {$ref: "#/$defs/pose", description: "placement of the root link in the world"}
      tool: {$ref: "#/$defs/pose", description: "tool frame relative to the tip link"}
      acceleration: {$ref: "#/$defs/positive", description: "max |acceleration| of every joint, rad/s^2 (URDF has none; default: none)"}
      limits:
        description: "per-joint overrides of the URDF's limits, by URDF joint name"
        type: object
        additionalProperties:
          type: object
          additionalProperties: false
          properties:
            lower: {type: number}
            upper: {type: number}
            velocity: {$ref: "#/$defs/positive"}
            acceleration: {oneOf: [{type: "null"}, {$ref: "#/$defs/positive"}]}
            effort: {$ref: "#/$defs/positive"}
      posture:
        description: "reference joints, rad: where the numeric IK starts (it picks the branch) and the value of held joints"
        type: array
        items: {type: number}
      collision:
        description: "collision geometry: urdf (default: the URDF's collision elements, meshes as their convex hulls), none, or {capsules: r} (a capsule of radius r m from each joint to the next, the last to the tool)"
        oneOf:
          - {enum: [urdf, none]}
          - type: object
            additionalProperties: false
            required: [capsules]
            properties:
              capsules: {$ref: "#/$defs/positive"}
      hold:
        description: "joints (system names) held at the posture: the stated redundancy resolution of an arm with more joints than its grasp fixes"
        type: array
        items: {type: string}
  object:
    type: object
    additionalProperties: false
    required: [name, mass]
    properties:
      name: {$ref: "#/$defs/name"}
      mass: {$ref: "#/$defs/positive", description: "kg"}
      inertia:
        description: "about the centre of mass, object frame, kg.m^2"
        type: object
        additionalProperties: false
        required: [ixx, iyy, izz]
        properties:
          ixx: {$ref: "#/$defs/nonnegative"}
          iyy: {$ref: "#/$defs/nonnegative"}
          izz: {$ref: "#/$defs/nonnegative"}
          ixy: {type: number}
          ixz: {type: number}
          iyz: {type: number}
      shape:
        description: "a uniform solid; gives the inertia when 'inertia' is absent"
        type: object
        additionalProperties: false
        minProperties: 1
        maxProperties: 1
        properties:
          box: {type: array, items: {$ref: "#/$defs/positive"}, minItems: 3, maxItems: 3, description: "side lengths x, y, z, m"}
          sphere: {$ref: "#/$defs/positive", description: "diameter, m"}
  obstacle:
    description: "a fixed obstacle: one shape and its pose in the world (m, rad; planar systems: x, y, yaw)"
    type: object
    additionalProperties: false
    required: [name, pose]
    properties:
      name: {$ref: "#/$defs/name"}
      box: {type: array, items: {$ref: "#/$defs/positive"}, minItems: 3, maxItems: 3, description: "side lengths x, y, z, m (centred on the pose)"}
      cylinder:
        description: "radius and length (along the pose's z axis), m"
        type: object
        additionalProperties: false
        required: [radius, length]
        properties:
          radius: {$ref: "#/$defs/positive"}
          length: {$ref: "#/$defs/positive"}
      sphere:
        type: object
        additionalProperties: false
        required: [radius]
        properties:
          radius: {$ref: "#/$defs/positive"}
      pose: {$ref: "#/$defs/pose"}
  grasp:
    type: object
    additionalProperties: false
    required: [arm, type, pose]
    properties:
      arm: {$ref: "#/$defs/name"}
      type: {enum: [rigid, point], description: "rigid: force and moment; point: force only"}
      pose: {$ref: "#/$defs/pose", description: "tool frame of the arm in the object frame"}
  endpoint:
    description: "an object pose: {x, y, z, roll, pitch, yaw} (planar: {x, y, yaw}), or {arm, q[, yaw]}: the pose that puts that arm's tool at its grasp with joints q"
    type: object
    additionalProperties: false
    properties:
      x: {type: number}
      y: {type: number}
      z: {type: number}
      roll: {type: number}
      pitch: {type: number}
      yaw: {type: number}
      arm: {$ref: "#/$defs/name"}
      q: {type: array, items: {type: number}, minItems: 1}
  scenario:
    type: object
    additionalProperties: false
    required: [name, start, goal]
    properties:
      name: {$ref: "#/$defs/name"}
      description: {type: string}
      start: {$ref: "#/$defs/endpoint"}
      goal: {$ref: "#/$defs/endpoint"}
      criterion: {enum: [min_time, time_torque, time_torque_power]}
      mu: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
      alpha: {type: number, minimum: 0, maximum: 1}
      mode: {enum: [dynamic, kinematic]}
      knots: {type: integer, minimum: 1, maximum: 12}
      clearance: {$ref: "#/$defs/nonnegative", description: "minimum distance between every checked pair of collision bodies, m (default: the planning node's)"}
      environment:
        description: "obstacles of this transfer only, added to the system's environment (e.g. a fixture)"
        type: array
        items: {$ref: "#/$defs/obstacle"}
      knot_spacing:
        description: "the knots' lambda: uniform k/(K+1) (default), or cosine (closer near the ends: for limits without acceleration bounds, where the optimum ramps at once)"
        enum: [uniform, cosine]
      branches:
        description: "IK branch per arm: elbow sign +1 or -1 (2- and 3-joint planar arms); default: the branch of the start"
        type: object
        additionalProperties: {enum: [1, -1]}
      reference:
        description: "what the source thesis reports for this case (kept verbatim; not used by the planner)"
        type: object
