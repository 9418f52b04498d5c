"""The classes stage (``rules/classes.smk``): feature equivalence classes (thesis Alg. 6.3).

``equivalence`` groups matched features into classes, ``geometry`` checks them against the
nominal camera poses, ``gather`` composes the two for the gather step
(:func:`~.gather.gather_classes` with typed ``GeometryParams``), ``truth`` scores them against a
rendered ground truth, and ``tables`` holds the stage's Arrow tables in and out.
"""
