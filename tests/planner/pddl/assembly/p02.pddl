; A second instance written for these tests: one shared resource (a jig) needed by both
; sub-assemblies, so it must be released and committed again.
(define (problem assembly-two-subs)
  (:domain assembly)
  (:objects whole left right pin1 pin2 nut - assembly jig - resource)
  (:init (available pin1) (available pin2) (available nut) (available jig)
         (part-of left whole) (part-of right whole)
         (part-of pin1 left) (part-of pin2 right) (part-of nut right)
         (assemble-order pin2 nut right)
         (requires left jig) (requires right jig) (requires whole jig))
  (:goal (and (complete whole))))
