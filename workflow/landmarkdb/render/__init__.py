"""The render stage (``rules/render.smk``): a synthetic preset rendered with its ground truth.

``scene`` describes a room of axis-aligned textured rectangles, ``room`` builds the preset's
room, ``textures`` its procedural textures, ``capture`` the capture plan and true cameras,
``raycast`` the exact ray caster (images and pixel -> surface point), ``presets`` checks the
presets beyond the config schema, and ``synthesize`` writes the preset in the dataset format.
"""
