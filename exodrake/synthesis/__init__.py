"""The leg's geometry synthesis, before the pipeline: the reference leg
(``reference``), what every candidate is measured with (``leg``), and a leg
fitted to a patient (``stride``, ``polish``, ``patient_leg``; its comparison
page ``comparison``, ``design_page``); needs scipy."""
