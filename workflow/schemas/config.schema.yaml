$schema: "https://json-schema.org/draft/2020-12/schema"
description: landmarkdb pipeline configuration (config.yaml)
type: object
additionalProperties: false
required: [dataset, render, features]

$defs:
  positive: {type: number, exclusiveMinimum: 0}
  nonnegative: {type: number, minimum: 0}
  xy: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
  preset:
    type: object
    additionalProperties: false
    required: [seed, room_size, grid, headings_deg, camera, jitter, exposure, obstacles, textures, supersampling]
    properties:
      seed: {type: integer, minimum: 0}
      room_size:
        type: array
        items: {$ref: "#/$defs/positive"}
        minItems: 3
        maxItems: 3
      grid:
        type: object
        additionalProperties: false
        required: [shape, spacing, origin]
        properties:
          shape:
            type: array
            items: {type: integer, minimum: 1}
            minItems: 2
            maxItems: 2
          spacing: {$ref: "#/$defs/positive"}
          origin: {$ref: "#/$defs/xy"}
      headings_deg:
        type: array
        items: {type: number, minimum: -360, maximum: 360}
        minItems: 1
        uniqueItems: true
      camera:
        type: object
        additionalProperties: false
        required: [width, height, hfov_deg, height_m]
        properties:
          width: {type: integer, minimum: 16}
          height: {type: integer, minimum: 16}
          hfov_deg: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 170}
          height_m: {$ref: "#/$defs/positive"}
      jitter:
        type: object
        additionalProperties: false
        required: [position_m, yaw_deg, tilt_deg]
        properties:
          position_m: {$ref: "#/$defs/nonnegative"}
          yaw_deg: {$ref: "#/$defs/nonnegative"}
          tilt_deg: {$ref: "#/$defs/nonnegative"}
      exposure:
        type: object
        additionalProperties: false
        required: [gain_sigma, noise_sigma]
        properties:
          gain_sigma: {type: number, minimum: 0, maximum: 0.5}
          noise_sigma: {$ref: "#/$defs/nonnegative"}
      obstacles:
        type: array
        items:
          type: array
          items: {type: number}
          minItems: 5
          maxItems: 5
      textures:
        type: object
        additionalProperties: false
        required: [texels_per_m, posters, repeated_posters, floor_tile_m]
        properties:
          texels_per_m: {type: integer, minimum: 20, maximum: 2000}
          posters: {type: integer, minimum: 0}
          repeated_posters: {type: integer, minimum: 0}
          floor_tile_m: {$ref: "#/$defs/positive"}
      supersampling: {type: integer, minimum: 1, maximum: 8}

properties:
  dataset:
    type: string
    pattern: "^[A-Za-z0-9_.-]+$"
    description: folder under data/ to process
  render:
    type: object
    additionalProperties: false
    required: [presets]
    properties:
      presets:
        type: object
        additionalProperties: {$ref: "#/$defs/preset"}
  features:
    type: object
    additionalProperties: false
    required: [chunks, sift]
    properties:
      chunks: {type: integer, minimum: 1, maximum: 4096}
      sift:
        type: object
        additionalProperties: false
        required: [nfeatures, n_octave_layers, contrast_threshold, edge_threshold, sigma]
        properties:
          nfeatures: {type: integer, minimum: 0}
          n_octave_layers: {type: integer, minimum: 1, maximum: 10}
          contrast_threshold: {$ref: "#/$defs/positive"}
          edge_threshold: {$ref: "#/$defs/positive"}
          sigma: {$ref: "#/$defs/positive"}
