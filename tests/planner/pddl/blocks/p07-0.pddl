; Seven blocks, written for these tests in the style of the IPC-2000 instances.
(define (problem blocks-7-0)
  (:domain blocks)
  (:objects a b c d e f g)
  (:init (clear a) (clear d) (clear g) (ontable c) (ontable f) (ontable g) (on a b) (on b c)
         (on d e) (on e f) (handempty))
  (:goal (and (on c a) (on a e) (on e g) (on b d) (on d f))))
