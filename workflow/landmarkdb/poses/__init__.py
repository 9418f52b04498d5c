"""The poses stage (``rules/poses.smk``): camera poses from the feature classes ([D0] Ch. 6).

``pairs`` composes the pairs step (:func:`~.pairs.compute_pairs` with typed ``PairParams``):
``motion`` estimates pairwise motion from correspondences, ``image_matching`` adds descriptor
matches between overlapping views; ``rotation_fit`` and ``translation_fit`` fit rotations and
positions, ``fit`` composes them into our estimate (:func:`~.fit.fit_dataset` with typed
``FitParams``), ``refine`` bundle-adjusts it (:func:`~.refine.refine_dataset`), ``colmap``
runs the COLMAP cross-check (per-component databases and their merge), ``metrics`` scores poses against a reference, and ``tables`` holds
the stage's Arrow tables.
"""
