; A small assembly instance written for these tests: the frob needs a clamp and is made of a
; widget (first) and a fastener; the widget needs a drill and is made of a bolt and a sprocket,
; with a transient gimcrack that must go in before the sprocket and come out after it.
(define (problem assembly-frob)
  (:domain assembly)
  (:objects frob widget fastener bolt sprocket gimcrack - assembly clamp drill - resource)
  (:init (available fastener) (available bolt) (available sprocket) (available gimcrack)
         (available clamp) (available drill)
         (part-of widget frob) (part-of fastener frob) (assemble-order widget fastener frob)
         (part-of bolt widget) (part-of sprocket widget) (transient-part gimcrack widget)
         (assemble-order gimcrack sprocket widget) (remove-order sprocket gimcrack widget)
         (requires frob clamp) (requires widget drill))
  (:goal (complete frob)))
