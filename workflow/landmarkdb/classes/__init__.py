"""The classes stage (``rules/classes.smk``): feature equivalence classes (thesis Alg. 6.3).

``equivalence`` matches features and groups the matches into classes, ``geometry`` checks them
against the nominal camera poses; ``match`` composes one match job (:func:`~.match.match_block`
with typed ``MatchParams``) and ``gather`` the gather step (:func:`~.gather.gather_classes` with
typed ``GeometryParams``); ``truth`` scores them against a rendered ground truth
(:func:`~.truth.score_dataset`), and ``tables`` holds the stage's Arrow tables in and out.
"""
